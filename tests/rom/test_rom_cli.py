"""``deafm rom ...`` through deafm.cli.main."""

import json

import numpy as np
import pytest

from deafm import presets

from deafm_rom import ROM
from deafm.cli import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_coefficients_json_matches_api(capsys):
    out = _json(capsys, ["rom", "coefficients", "--json"])
    c = ROM(presets.paper()).coefficients
    # JSON round trip of a float is exact (repr); 1e-15 only absorbs a last-bit difference
    assert out["groups"]["alpha_c"] == pytest.approx(c.alpha_c, rel=1e-15)
    assert out["Y"]["Y9"] == pytest.approx(c.Y["Y9"], rel=1e-15)
    assert out["params"]["L"] == 60e-6 and out["nondim"]["eta1"] == 52.0
    # SI frequency = omega0 / (2 pi time_scale), computed here independently; 1e-12: rounding
    assert out["omega0_hz"] == pytest.approx(c.omega0 / (2 * np.pi * out["time_scale_s"]), rel=1e-12)


def test_coefficients_text_and_variational(capsys):
    assert main(["rom", "coefficients", "--set", "formulation=variational", "--set", "n_modes=2"]) == 0
    text = capsys.readouterr().out
    assert "variational, 2 mode(s)" in text and "Y9   shape (2, 2, 2, 2)" in text


def test_simulate_json_and_plot(capsys, tmp_path):
    png = tmp_path / "sim.png"
    out = _json(capsys, ["rom", "simulate", "--t-end", "0.3", "--n-points", "31", "--rtol", "1e-8",
                         "--method", "LSODA", "--json", "--plot", str(png)])
    assert out["status"] == 0 and out["event"] is None and len(out["W"]) == 31
    assert out["W"][0] == pytest.approx(1e-4, rel=1e-12)  # the initial condition itself
    assert out["t_s"][-1] == pytest.approx(0.3 * out["time_scale_s"], rel=1e-12)  # t* scale of Eq. 18
    assert png.stat().st_size > 1000


def test_simulate_contact_reported(capsys):
    out = _json(capsys, ["rom", "simulate", "--set", "phi_ac=20", "--set", "Omega=5", "--W0", "0.0004982",
                         "--t-end", "2", "--n-points", "201", "--method", "LSODA", "--rtol", "1e-9",
                         "--json"])
    assert out["status"] == 1 and out["event"]["kind"] == "contact"
    assert out["event"]["gap"] == pytest.approx(0.165e-9, rel=1e-6)  # event root finder precision


def test_static_ref42(capsys, tmp_path):
    png = tmp_path / "static.png"
    out = _json(capsys, ["rom", "static", "--preset", "ref42", "--z-max", "20e-9", "--json",
                         "--plot", str(png)])
    (Zf, df), = out["curve"]["folds_m"]
    assert 1.2e-9 < Zf < 1.3e-9 and Zf == pytest.approx(1.5 * df, rel=1e-9)  # one-mode closed form
    assert out["equilibrium"]["stable"] and png.exists()


def test_backbone_and_frc(capsys):
    out = _json(capsys, ["rom", "backbone", "--json", "--n", "5"])
    assert out["kind"] == "softening" and len(out["omega"]) == 5
    out = _json(capsys, ["rom", "backbone", "--set", "formulation=variational", "--json"])
    assert out["kind"] == "hardening"
    out = _json(capsys, ["rom", "frc", "--set", "phi_ac=20", "--set", "c=0.1", "--json", "--n", "50"])
    assert len(out["sigma"]) == 2 and len(out["a"]) == 50 and out["jumps"] == []
    out = _json(capsys, ["rom", "frc", "--set", "phi_ac=20", "--printed", "--json", "--n", "50"])
    assert out["printed"] is True and len(out["jumps"]) == 1


def test_cli_errors_are_reported(capsys):
    assert main(["rom", "frc", "--set", "phi_ac=0"]) == 2  # an explicit phi_ac = 0: no forcing
    assert "F1" in capsys.readouterr().err
    assert main(["rom", "coefficients", "--set", "n_modes=0"]) == 2
    assert "n_modes" in capsys.readouterr().err
    assert main(["rom", "simulate", "--set", "Z=-1"]) == 2
    assert "Z" in capsys.readouterr().err
