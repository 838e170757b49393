"""Approach curves of the ROM and the FE at presets.tapping() (base drive at resonance, ~10 nm free
amplitude): the exact dRhat/dZ column of both adapters, the ROM's continued jump into contact
against a time-domain approach ramp (BDF, ``simulate(Z_ramp=...)``), the two DMT branches
(oscillating and stuck) with the approach/retract paths, and the CLI."""

import json
import math

import numpy as np
import pytest

from deafm import presets
from deafm.cli import main
from deafm.periodic.branches import hb_residual_dZ
from deafm.periodic.fourier import real_basis
from deafm.periodic.hb import hb_residual
from deafm_fe import BeamFE
from deafm_fe.periodic import FESystem
from deafm_rom import ROM
from deafm_rom.periodic import ROMSystem

NEAR = (3e-9, 1.5e-9)  # the soft lever (0.17 N/m) jumps into contact near Z = 1.95 nm


@pytest.mark.parametrize("law, Z", [("vdw", 3e-9), ("dmt", 3e-9), ("dmt", 1e-9)])
@pytest.mark.parametrize("model", ["rom", "fe"])
def test_dz_column_against_a_central_difference(model, law, Z):
    p = presets.tapping(force_law=law, Z=Z)
    m = ROM(p, n_modes=2) if model == "rom" else BeamFE(p, 6)
    s = ROMSystem(m) if model == "rom" else FESystem(m.system)
    x = m.periodic_orbit(p.Omega, harmonics=5).info["x"]
    basis = real_basis(5)
    exact = hb_residual_dZ(s, basis, 1, x)
    h = 1e-15  # m: Z ~ 1e-9, rounding of R ~ 1e-16 relative
    fd = (hb_residual(s.at(Z=Z + h), basis, 1, x, jacobian=False)[0]
          - hb_residual(s.at(Z=Z - h), basis, 1, x, jacobian=False)[0]) / (2 * h)
    assert np.max(np.abs(exact - fd)) <= 1e-7 * np.max(np.abs(exact))


@pytest.fixture(scope="module")
def vdw_curve():
    return ROM(presets.tapping(force_law="vdw")).approach_curve(NEAR, harmonics=9)


def test_rom_vdw_ramp_reaches_contact_just_past_the_fold(vdw_curve):
    """A slow approach ramp (0.6 nm in 100 drive periods) from the stable orbit at 2.4 nm reaches
    the contact distance (the run's contact event) below the continued fold Z_A -- there is no
    orbit nearby past it -- and within one amplitude relaxation time 2 / c of the ramp past it."""
    c = vdw_curve
    assert len(c.folds) == 1
    zA = c.folds[0][0]
    assert c.approach.end == "no stable state"  # the jump to contact: no state of the branch left
    p = presets.tapping(force_law="vdw")
    cut = int(np.nonzero(~c.stable)[0][0])
    k = int(np.argmin(np.abs(c.Z[:cut] - 2.4e-9)))
    z0, z1, n = float(c.Z[k]), 1.8e-9, 100
    t_end = n * 2 * math.pi / p.Omega
    y0 = c.orbits[k].info["state0"]
    tr = ROM(p.replace(Z=z0)).simulate(t_end, W0=float(y0[0]), Wdot0=float(y0[1]), Z_ramp=(z0, z1),
                                       t_eval=32 * n + 1, rtol=1e-7)
    assert tr.status == 1 and tr.event.kind == "contact"
    z_contact = z0 + (z1 - z0) * tr.event.t / t_end
    relax = abs(z1 - z0) / t_end * 2.0 / p.nondim.c
    assert zA - relax < z_contact < zA


@pytest.fixture(scope="module")
def dmt_curve():
    return ROM(presets.tapping()).approach_curve(NEAR, harmonics=9)


def test_rom_dmt_jumps_into_contact_and_stays_stuck(dmt_curve):
    c, a0 = dmt_curve, presets.tapping().a0
    assert c.info["n_branches"] == 2 and set(np.unique(c.branch)) == {0, 1}
    # branch 0 (oscillating, out of contact) folds; branch 1 (stuck: gap below a0 throughout) is stable
    assert len(c.folds) >= 1 and np.all(c.min_gap[c.branch == 0][c.stable[c.branch == 0]] > a0)
    stuck = c.branch == 1
    assert np.all(c.stable[stuck]) and np.all(c.min_gap[stuck] < a0)
    # the approach: one jump, at or above the fold (a period doubling may come first), down to a
    # stuck state of small amplitude; then down to Z_near on the stuck branch
    app = c.approach
    assert app.end == "range done" and len(app.jumps) == 1
    j = app.jumps[0]
    assert j.Z >= c.folds[0][0] and j.amplitude_to < j.amplitude_from
    after = np.nonzero(app.jump)[0][0]
    assert np.all(app.min_gap[after:] < a0)
    # the retract from Z_near stays stuck over the whole window (pull-off lies far beyond): the
    # window (Z_A, Z_far) is bistable -- the two sweeps differ there
    ret = c.retract
    assert ret.end == "range done" and not ret.jumps and np.all(ret.min_gap < a0)
    z = 2.5e-9
    a_app = np.interp(z, app.Z[::-1], app.amplitude[::-1])
    a_ret = np.interp(z, ret.Z, ret.amplitude)
    assert a_app > 5 * a_ret


def test_cli_rom_approach(tmp_path, capsys):
    csv = tmp_path / "a.csv"
    rc = main(["rom", "approach", "--preset", "tapping", "--z-far", "3e-9", "--z-near", "1.5e-9",
               "--harmonics", "5", "--json", "--csv", str(csv)])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    assert out["Omega_source"] == "parameters" and out["curve"]["approach"]["jumps"]
    assert out["params"]["force_law"] == "dmt"
    text = csv.read_text()
    assert "curve,Z_m,amplitude_m" in text and "\napproach," in text and "\nfold," in text


def test_cli_bad_z(capsys):
    rc = main(["fe", "approach", "--preset", "tapping", "--z-far", "1e-9", "--z-near", "2e-9"])
    assert rc != 0
    assert "--z-near must be below --z-far" in capsys.readouterr().err
