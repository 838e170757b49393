"""Review of ``deafm rom``: --plot on every subcommand, --json with SI and nondimensional values,
signal analysis of simulated runs against Eq. 39 and the mean-voltage closed form, unstable omega0."""

import json

import numpy as np
import pytest

from deafm import presets

from deafm_rom import ROM
from deafm.cli import main

PNG = b"\x89PNG\r\n\x1a\n"


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("argv", [
    ["coefficients", "--set", "n_modes=3"],
    ["simulate", "--t-end", "0.5", "--n-points", "201", "--method", "LSODA", "--rtol", "1e-8"],
    ["simulate", "--t-end", "1.5", "--n-points", "301", "--method", "LSODA", "--rtol", "1e-8",
     "--set", "phi_ac=20", "--set", "Omega=5", "--model", "cubic"],
    ["static", "--preset", "ref42", "--z-max", "5e-9"],
    ["backbone", "--n", "11"],
    ["frc", "--set", "phi_ac=20", "--set", "c=0.1", "--n", "50"],
])
def test_every_subcommand_writes_its_plot(capsys, tmp_path, argv):
    png = tmp_path / f"{argv[0]}.png"
    assert main(["rom", *argv, "--plot", str(png)]) == 0
    capsys.readouterr()
    data = png.read_bytes()
    # a rendered figure with lines and labels is tens of kB; an empty canvas is ~ 2-5 kB
    assert data[:8] == PNG and len(data) > 10_000
    assert [p.name for p in tmp_path.iterdir()] == [png.name]  # atomic: no temporary left


def test_simulate_dominant_frequency_is_the_eq39_backbone(capsys):
    out = _json(capsys, ["rom", "simulate", "--t-end", "10", "--n-points", "2001", "--method", "LSODA",
                         "--rtol", "1e-10", "--json"])
    rom = ROM(presets.paper())
    a = out["analysis"]
    shift = rom.backbone(1e-4) - rom.coefficients.omega0  # Eq. 39: kappa a0^2 = -0.0123
    # measured |omega_FFT - omega_39| = 1.6e-5 = 0.13 % of the shift (the Taylor truncation of f
    # and O(eps) terms of multiple scales); 1 % of the shift separates it from omega0 (100 %)
    assert abs(a["dominant_omega"] - rom.backbone(1e-4)) < 0.01 * abs(shift)
    # SI value through the time scale of Eq. 18, computed here independently
    assert a["dominant_hz"] == pytest.approx(a["dominant_omega"] / (2 * np.pi * out["time_scale_s"]),
                                             rel=1e-12)
    assert a["poincare"] is None  # no AC voltage: no forcing period


def test_forced_run_frequency_and_poincare_section(capsys):
    """phi_ac = 20 V at Omega = 5: the free oscillation sees the mean voltage V_DC (1 + V_AC^2/2)
    (Eq. 40 averaged over a period), so omega^2 = omega0^2 + V_DC V_AC^2/2 (Y10 + B Y11)/M."""
    argv = ["rom", "simulate", "--set", "phi_ac=20", "--set", "Omega=5", "--t-end", "10",
            "--n-points", "2001", "--method", "LSODA", "--rtol", "1e-10", "--json"]
    out = _json(capsys, argv)
    rom = ROM(presets.paper(phi_ac=20.0, Omega=5.0))
    c, nd = rom.coefficients, rom.nd
    y = c.Y
    om2 = c.omega0**2 + nd.V_DC * nd.V_AC**2 / 2 * (y["Y10"] + c.B * y["Y11"]) / c.M
    expected = np.sqrt(om2) + (rom.backbone(1e-4) - c.omega0)  # plus the Eq. 39 amplitude shift
    a = out["analysis"]
    # mean-voltage shift +0.0089; measured deviation 2e-4, the second-order parametric effect of
    # the (F2 + F3) cos(Omega t) W term, ~ omega0 h^2 / 8 with h = |F2| / omega0^2 = 8.7e-3
    assert abs(a["dominant_omega"] - expected) < 1e-3
    assert abs(a["dominant_omega"] - rom.backbone(1e-4)) > 5e-3  # the mean shift is really there
    # stroboscopic section at 2 pi / Omega: one point per forcing period in [0, 10]
    P = a["poincare"]
    assert P["period"] == pytest.approx(2 * np.pi / 5.0, rel=1e-15)
    assert len(P["t"]) == int(np.floor(10 * 5.0 / (2 * np.pi))) + 1
    np.testing.assert_allclose(np.diff(P["t"]), 2 * np.pi / 5.0, rtol=1e-12)
    # the section points lie on the trajectory: W at t = 0 is the initial condition
    assert P["W"][0] == pytest.approx(1e-4, rel=1e-12)


def test_json_carries_si_and_nondimensional_values(capsys):
    out = _json(capsys, ["rom", "static", "--preset", "ref42", "--z-max", "5e-9", "--json"])
    L = out["params"]["L"]
    cur = out["curve"]
    np.testing.assert_allclose(np.array(cur["Z"]) * L, cur["Z_m"], rtol=1e-15)
    (zf, df), = cur["folds"]
    # one-mode closed form (see test_rom_static): Z* = 1.5 Delta* in either unit system
    assert zf == pytest.approx(1.5 * df, rel=1e-9) and zf * L == pytest.approx(cur["folds_m"][0][0], rel=1e-14)
    out = _json(capsys, ["rom", "backbone", "--n", "3", "--a-max", "1e-4", "--json"])
    # tip amplitude |phi_1(1)| a L = 2 a L (docs/reference.md#mode-shapes)
    assert out["tip_amplitude_m"][-1] == pytest.approx(2 * 1e-4 * out["params"]["L"], rel=1e-12)
    assert out["omega0_hz"] == pytest.approx(out["omega0"] / (2 * np.pi * out["time_scale_s"]), rel=1e-12)
    out = _json(capsys, ["rom", "frc", "--set", "phi_ac=20", "--set", "c=0.1", "--n", "20", "--json"])
    np.testing.assert_allclose(np.array(out["Omega_hz"]),
                               np.array(out["Omega"]) / (2 * np.pi * out["time_scale_s"]), rtol=1e-12)


def test_coefficients_cli_with_unstable_linearisation(capsys):
    argv = ["rom", "coefficients", "--set", "phi_dc=400", "--set", "formulation=variational"]
    out = _json(capsys, [*argv, "--json"])
    assert out["groups"]["omega0"] is None and out["omega0_hz"] is None
    assert out["groups"]["omega0_squared"] < 0 and "divergence voltage" in out["note"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "omega0 = undefined" in text and "divergence voltage" in text
    assert main(["rom", "backbone", "--set", "phi_dc=400", "--set", "formulation=variational"]) == 2
    assert "divergence voltage" in capsys.readouterr().err


def test_simulate_cli_cubic_options_reach_the_integrator(capsys):
    base = ["rom", "simulate", "--model", "cubic", "--set", "phi_ac=20", "--set", "Omega=5", "--t-end", "0.2",
            "--n-points", "21", "--json"]
    out = _json(capsys, [*base, "--keep-vac2", "--keep-constant"])
    assert out["info"]["keep_vac2"] is True and out["info"]["keep_constant"] is True
    out0 = _json(capsys, base)
    assert out0["info"]["keep_vac2"] is False and out0["W"] != out["W"]


def test_static_cli_below_the_jump_distance(capsys):
    # Z = 1 nm is below the one-mode jump-to-contact separation (1.94 nm for the paper preset):
    # there is no equilibrium to start the Delta(Z) curve from; a clear error, not a traceback
    assert main(["rom", "static", "--set", "Z=1e-9"]) == 2
    err = capsys.readouterr().err
    assert "Z: no equilibrium" in err and "jump-to-contact" in err
    out = _json(capsys, ["rom", "static", "--json"])
    assert out["equilibrium"]["stable"] and out["equilibrium_error"] is None
    # the one-mode linearised frequency about the (tiny) static deflection is omega0 (Eq. 37)
    assert out["frequencies"][0] == pytest.approx(ROM(presets.paper()).coefficients.omega0, rel=1e-9)
    assert out["frequencies_hz"][0] == pytest.approx(out["frequencies"][0] / (2 * np.pi * out["time_scale_s"]),
                                                     rel=1e-12)


@pytest.mark.parametrize("argv, name", [
    (["backbone", "--a-max=-1e-4"], "--a-max"), (["backbone", "--a-max", "nan"], "--a-max"),
    (["backbone", "--n", "1"], "--n"), (["frc", "--set", "phi_ac=20", "--n", "1"], "n must be"),
    (["simulate", "--n-points", "1"], "--n-points"), (["simulate", "--t-end", "0"], "--t-end"),
    (["simulate", "--keep-vac2"], "keep_constant and keep_vac2"),
    (["static", "--z-min=-1e-9"], "--z-min must be"), (["static", "--contact-gap", "1"], "contact_gap"),
])
def test_cli_bad_arguments_exit_2_with_the_name(capsys, argv, name):
    assert main(["rom", *argv]) == 2
    assert name in capsys.readouterr().err
