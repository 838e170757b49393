"""Issue 9, CLI half: each reproduced case of the issue run through ``deafm.cli.main`` in-process.

Exit codes (deafm.cli): 0 done, 1 solver failure (one paragraph), 2 usage error naming the
argument, 130 interrupted. References are independent of the code under test: omega0 = 41.12 and
60632 are the numbers printed in the issue (from the linearised model at those parameters), the
Nyquist limit is pi / dt of the grid the user asked for.
"""

from __future__ import annotations

import csv
import json
import os
import re

import numpy as np
import pytest

from deafm import presets
from deafm.cli import main, plain


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return rc, out, err


def _json(capsys, argv):
    rc, out, err = _run(capsys, argv)
    assert rc == 0, err
    return json.loads(out)


# -- item 1: a silently wrong result -----------------------------------------------------------

def test_aliasing_grid_is_refused_with_the_nyquist_limit(capsys):
    # 2001 points on [0, 500]: pi / dt = 12.57 < omega0 = 41.12, the issue's alias (9.158)
    rc, _, err = _run(capsys, ["rom", "simulate", "--t-end", "500", "--method", "LSODA", "--n-points", "2001"])
    assert rc == 2 and "--n-points 2001" in err and "Nyquist limit pi/dt = 12.5664" in err
    rc, _, err = _run(capsys, ["rom", "simulate", "--set", "phi_dc=1e6", "--t-end", "0.5", "--n-points", "2001"])
    assert rc == 2 and "Nyquist limit pi/dt = 12566.4" in err
    omega = float(re.search(r"may hold omega = ([0-9.e+]+);", err).group(1))
    assert omega == pytest.approx(60632, rel=2e-3)  # the issue's correct frequency


def test_automatic_sampling_reports_omega0_not_an_alias(capsys):
    # t_end = 200: the old default of 2001 points had pi / dt = 31.4 < 41.12 (an alias)
    out = _json(capsys, ["rom", "simulate", "--t-end", "200", "--method", "LSODA", "--rtol", "1e-6", "--json"])
    assert abs(out["analysis"]["dominant_omega"] - 41.12) < 0.03
    dt = out["t"][1] - out["t"][0]
    assert np.pi / dt > 41.12


@pytest.mark.slow
@pytest.mark.parametrize("argv, expected", [
    (["--t-end", "500", "--method", "LSODA"], 41.12),
    (["--set", "phi_dc=1e6", "--t-end", "0.5"], 60632.0),
])
def test_issue_runs_report_the_true_frequency(capsys, argv, expected):
    """The issue's exact command lines: the true frequency, or (phi_dc = 1e6: BDF at rtol 1e-10 gives
    up at t = 0.147, measured) a solver-failure paragraph -- never the alias."""
    rc, out, err = _run(capsys, ["rom", "simulate", *argv, "--json"])
    if rc == 1:
        assert "solver failure" in err and "No frequency is reported" in err
        assert json.loads(out)["analysis"]["dominant_omega"] is None
    else:
        assert rc == 0 and json.loads(out)["analysis"]["dominant_omega"] == pytest.approx(expected, rel=1e-3)


# -- item 2: tracebacks instead of errors -------------------------------------------------------

@pytest.mark.parametrize("argv", [
    ["fe", "static", "--set", "Z=1e-9"],
    ["fe", "modes", "--set", "Z=1e-9"],
    ["fe", "convergence", "--set", "Z=1e-9", "--quantity", "tip", "--n-list", "4", "8"],
])
def test_solver_failures_exit_1_with_one_paragraph(capsys, argv):
    rc, _, err = _run(capsys, argv)
    assert rc == 1
    lines = [ln for ln in err.splitlines() if ln.strip()]
    # Z = 1 nm is below the jump-to-contact separation: the static solve reports "no equilibrium"
    # with its evidence, the fold located on the load path (deafm_fe.static)
    assert len(lines) == 1 and lines[0].startswith("deafm: solver failure (StaticSolveError): no equilibrium")
    assert "fold" in lines[0]


def test_traceback_option_shows_the_stack(capsys):
    assert main(["--traceback", "fe", "static", "--set", "Z=1e-9"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "deafm: solver failure" in err
    assert main(["fe", "static", "--set", "Z=1e-9", "--traceback"]) == 1  # after the subcommand as well
    assert "Traceback" in capsys.readouterr().err


@pytest.fixture
def no_compute(monkeypatch):
    """Any model computation fails the test: bad paths must be refused before one starts."""
    from deafm_fe.beam import BeamFE
    from deafm_rom.rom import ROM

    def boom(*a, **k):
        raise AssertionError("a computation started before the bad path was refused")

    for cls in (ROM, BeamFE):
        monkeypatch.setattr(cls, "__init__", boom)
    import deafm_verify.registry as reg

    monkeypatch.setattr(reg, "run_cases", boom)


def _bad_paths(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    folder = tmp_path / "folder"
    folder.mkdir()
    cases = [
        (["rom", "simulate", "--plot", str(afile / "x.png")], "--plot", "is a file, not a folder"),
        (["rom", "simulate", "--plot", "./"], "--plot", "names a folder"),
        (["rom", "static", "--plot", str(folder)], "--plot", "is a folder"),
        (["rom", "simulate", "--plot", str(tmp_path / "x.txt")], "--plot", "must end in .png, .pdf, .svg"),
        (["fe", "modes", "--csv", str(folder)], "--csv", "is a folder"),
        (["fe", "modes", "--csv", str(tmp_path / "x.json")], "--csv", "must end in .csv"),
        (["verify", "--out", str(afile)], "--out", "is a file"),
        (["verify", "--baseline", str(folder)], "--baseline", "is a folder"),
        (["verify", "--baseline", str(tmp_path / "missing.json")], "--baseline", "no such file"),
        (["rom", "coefficients", "--params", str(folder)], "--params", "is a folder"),
    ]
    if os.path.isdir("/proc"):
        cases += [(["verify", "--out", "/proc"], "--out", "not writable"),
                  (["rom", "simulate", "--plot", "/proc/x.png"], "--plot", "names nothing that can be written")]
    return cases


def test_bad_paths_are_refused_before_computing(capsys, tmp_path, no_compute):
    for argv, option, why in _bad_paths(tmp_path):
        rc, _, err = _run(capsys, argv)
        assert rc == 2, argv
        last = err.strip().splitlines()[-1]
        assert last.startswith("deafm: error:") and f"argument {option}:" in last and why in last, (argv, last)


@pytest.mark.parametrize("field, value", [("L", "1e308"), ("d", "1e-300"), ("Z", "1e-300"), ("mu", "1e-300"),
                                          ("phi_dc", "1e308")])
def test_extreme_values_are_named_usage_errors(capsys, field, value):
    rc, _, err = _run(capsys, ["rom", "coefficients", "--set", f"{field}={value}"])
    assert rc == 2 and err.startswith("deafm: error:") and f"{field} = " in err


# -- item 3: silent NaN and nonsense ------------------------------------------------------------

def test_nan_groups_and_nan_options_are_refused(capsys):
    rc, out, err = _run(capsys, ["rom", "coefficients", "--set", "H=1e308", "--json"])
    assert rc == 2 and "H = 1e+308" in err and out == ""
    rc, _, err = _run(capsys, ["rom", "simulate", "--t-min", "nan"])
    assert rc == 2 and "--t-min" in err and "nan" in err


def test_divergence_is_reported_as_such(capsys):
    rc, out, err = _run(capsys, ["rom", "simulate", "--W0", "5e-3"])
    assert rc == 1 and "solver failure" in err and "diverged" in err and "nan" not in err
    assert "dominant frequency: n/a" in out  # no number from a failed run


# -- item 5: misleading diagnoses ---------------------------------------------------------------

def test_fe_modes_prints_the_flutter_verdict(capsys):
    out = _json(capsys, ["fe", "modes", "--set", "phi_dc=1000", "--set", "n_elements=16", "--json"])
    om = [complex(o["re"], o["im"]) for o in out["omega"]]
    assert out["verdict"] == "flutter" and any(abs(o.imag) > 1e-3 * abs(o) for o in om)  # a complex pair
    out = _json(capsys, ["fe", "modes", "--set", "n_elements=16", "--json"])
    assert out["verdict"] == "stable" and all(isinstance(o, float) and o > 0 for o in out["omega"])


def test_fe_energy_balance_is_explained_and_an_unresolved_run_fails(capsys):
    rc, out, _ = _run(capsys, ["fe", "simulate", "--set", "n_elements=8", "--t-end", "0.5"])
    assert rc == 0 and "expected for the paper formulation" in out and "follower" in out
    rc, out, _ = _run(capsys, ["fe", "simulate", "--set", "n_elements=8", "--t-end", "0.5", "--set",
                               "formulation=variational"])
    assert rc == 0 and "closes to the integrator's accuracy" in out
    # the issue's --W0 1 (a tip two beam lengths away) is now refused up front, naming W0
    rc, _, err = _run(capsys, ["fe", "simulate", "--set", "n_elements=8", "--W0", "1"])
    assert rc == 2 and "W0 = 1.0" in err and "beam lengths" in err
    rc, out, err = _run(capsys, ["fe", "simulate", "--set", "n_elements=8", "--W0", "0.01"])
    assert rc == 1 and "UNRESOLVED" in out and "not resolved" in err


# -- item 6: interface friction -----------------------------------------------------------------

def test_parameter_files_and_their_precedence(capsys, tmp_path):
    toml = tmp_path / "p.toml"
    toml.write_text("[params]\nphi_dc = 50.0\nZ = 40e-9\n")
    js = tmp_path / "p.json"
    js.write_text(json.dumps({"phi_dc": 70.0, "stretching": False}))
    out = _json(capsys, ["rom", "coefficients", "--params", str(toml), "--json"])
    assert out["params"]["phi_dc"] == 50.0 and out["params"]["Z"] == 40e-9 and out["params"]["L"] == 60e-6
    out = _json(capsys, ["rom", "coefficients", "--params", str(toml), "--set", "phi_dc=60", "--json"])
    assert out["params"]["phi_dc"] == 60.0 and out["params"]["Z"] == 40e-9  # --set over the file
    out = _json(capsys, ["rom", "coefficients", "--preset", "ref42", "--params", str(js), "--json"])
    assert out["params"]["phi_dc"] == 70.0 and out["params"]["L"] == presets.ref42().L  # file over the preset
    assert out["params"]["stretching"] is False
    bad = tmp_path / "bad.toml"
    bad.write_text("phi_dc = 'x'\nfoo = 1\n")
    rc, _, err = _run(capsys, ["rom", "coefficients", "--params", str(bad)])
    assert rc == 2 and "--params" in err and "phi_dc" in err


@pytest.mark.parametrize("cmd", [
    ["rom", "simulate", "--t-end", "0.3", "--W0", "2e-4", "--rtol", "1e-8"],
    ["fe", "simulate", "--set", "n_elements=4", "--t-end", "0.05"],
    ["fe", "modes", "--set", "n_elements=6", "--k", "2"],
])
def test_json_output_replays_the_run(capsys, tmp_path, cmd):
    first = _json(capsys, [*cmd, "--set", "phi_dc=80", "--set", "Z=45e-9", "--set", "c=0.01", "--json"])
    f = tmp_path / "run.json"
    f.write_text(json.dumps(first))
    again = _json(capsys, [*cmd, "--params", str(f), "--json"])
    assert again == first
    base = _json(capsys, [*cmd, "--json"])  # the parameters did matter
    assert base["params"] != first["params"] and base != first


def test_csv_matches_the_json(capsys, tmp_path):
    for cmd in (["rom", "simulate", "--t-end", "0.3", "--n-points", "31"],
                ["fe", "simulate", "--set", "n_elements=4", "--t-end", "0.05"]):
        path = tmp_path / f"{cmd[0]}.csv"
        out = _json(capsys, [*cmd, "--json", "--csv", str(path)])
        lines = path.read_text().splitlines()
        assert lines[0].startswith("# params: ") and json.loads(lines[0][10:]) == out["params"]
        rows = list(csv.DictReader(lines[1:]))
        assert list(rows[0]) == ["t", "t_s", "W", "Wdot", "tip_m", "gap_m"]
        for key in rows[0]:
            np.testing.assert_array_equal([float(r[key]) for r in rows], out[key])  # repr round-trips
    for cmd in (["rom", "coefficients"], ["rom", "static"], ["rom", "backbone", "--n", "5"], ["rom", "frc", "--n", "20"],
                ["fe", "modes", "--set", "n_elements=4"], ["fe", "static", "--set", "n_elements=4"],
                ["fe", "critical-voltage", "--set", "n_elements=4", "--set", "formulation=variational"],
                ["fe", "convergence", "--n-list", "2", "4"]):
        path = tmp_path / "t.csv"
        rc, _, err = _run(capsys, [*cmd, "--csv", str(path)])
        assert rc == 0 and len(path.read_text().splitlines()) >= 3, (cmd, err)  # params, header, a row
        path.unlink()


def test_rom_and_fe_share_keys_and_units(capsys):
    rom = _json(capsys, ["rom", "simulate", "--t-end", "0.2", "--json"])
    fe = _json(capsys, ["fe", "simulate", "--set", "n_elements=4", "--t-end", "0.2", "--json"])
    shared = {"params", "formulation", "time_scale_s", "t", "t_s", "W", "Wdot", "tip_m", "gap_m", "status",
              "analysis"}
    assert shared <= set(rom) and shared <= set(fe)
    assert rom["params"] == fe["params"]
    # the same physical quantities: tip_m is W times the tip value of the paper's phi_1 (lengths in m)
    assert fe["tip_m"][0] == pytest.approx(rom["tip_m"][0], rel=1e-3)
    assert fe["t_s"][-1] == pytest.approx(0.2 * fe["time_scale_s"], rel=1e-12)
    st = _json(capsys, ["fe", "static", "--set", "n_elements=8", "--json"])
    assert {"tip_m", "gap_m"} <= set(st["equilibrium"]) and "tip" not in st


def test_all_lengths_are_metres(capsys):
    fe = _json(capsys, ["fe", "static", "--preset", "ref42", "--set", "n_elements=4", "--curve", "0.5e-9", "20e-9",
                        "--json"])
    rom = _json(capsys, ["rom", "static", "--preset", "ref42", "--z-min", "0.5e-9", "--z-max", "20e-9", "--json"])
    (zf, _), = fe["curve"]["folds_m"]
    (zr, _), = rom["curve"]["folds_m"]
    assert 1.2e-9 < zf < 1.35e-9 and zf == pytest.approx(zr, rel=0.02)  # Fig. 12 fold, both models
    rc, _, err = _run(capsys, ["fe", "static", "--contact-gap", "1e-9"])
    assert rc == 2 and "--contact-gap" in err and "--curve" in err


@pytest.mark.parametrize("argv", [
    ["rom", "simulate", "--W0", "-1e-4", "--t-end", "0.1"],
    ["rom", "simulate", "--W0", "-1E-4", "--Wdot0", "-2e-3", "--t-end", "0.1"],
    ["rom", "coefficients", "--set", "phi_dc=-50"],
    ["fe", "simulate", "--set", "n_elements=4", "--W0", "-.5e-4", "--t-end", "0.05"],
])
def test_negative_numbers_are_values(capsys, argv):
    rc, out, err = _run(capsys, [*argv, "--json"])
    assert rc == 0, err
    js = json.loads(out)
    if "W" in js:
        w0 = float(argv[argv.index("--W0") + 1])
        assert js["W"][0] == pytest.approx(w0, rel=1e-3)


def _all_actions():
    import argparse

    from deafm.cli import build_parser

    stack = [("deafm", build_parser())]
    while stack:
        name, parser = stack.pop()
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                stack += [(f"{name} {k}", v) for k, v in action.choices.items()]
            elif not isinstance(action, argparse._HelpAction):
                yield name, action


def test_every_option_has_help():
    missing = [f"{name} {'/'.join(a.option_strings) or a.dest}" for name, a in _all_actions()
               if not (a.help and a.help.strip())]
    assert missing == []
    names = {f"{n} {s}" for n, a in _all_actions() for s in a.option_strings}
    # the options the issue lists as undocumented exist (and are documented: above)
    for opt in ("rom simulate --Wdot0", "rom simulate --model", "rom simulate --method", "rom simulate --rtol",
                "rom simulate --atol", "rom backbone --n", "fe simulate --scheme", "fe convergence --quantity",
                "fe convergence --n-list"):
        assert f"deafm {opt}" in names


def test_options_that_did_nothing_are_gone_or_work(capsys):
    rc, _, err = _run(capsys, ["fe", "convergence", "--set", "n_elements=8"])  # --n-list sets the meshes
    assert rc == 2 and "unknown parameter 'n_elements'" in err and "model key of this command: formulation" in err
    rc, _, err = _run(capsys, ["fe", "static", "--plot", "x.png"])
    assert rc == 2 and "--curve" in err


@pytest.mark.parametrize("cmd", [["rom", "coefficients"], ["rom", "static"], ["rom", "backbone"], ["rom", "frc"],
                                 ["fe", "modes"], ["fe", "static"], ["fe", "critical-voltage"],
                                 ["fe", "convergence"], ["fe", "simulate"]])
def test_every_default_command_works(capsys, cmd):
    rc, out, err = _run(capsys, cmd)
    assert rc == 0 and out.strip(), err


def test_frc_default_forcing_is_stated(capsys):
    out = _json(capsys, ["rom", "frc", "--n", "30", "--json"])
    assert out["params"]["phi_ac"] == 20.0 and "phi_ac = 20 V" in out["note"]
    rc, _, err = _run(capsys, ["rom", "frc", "--set", "phi_ac=0"])
    assert rc == 2 and "F1" in err  # an explicit zero is honoured, and refused by Eq. 46


def test_messages_carry_no_numpy_reprs(capsys, monkeypatch):
    import deafm_rom.cli_rom as cr

    def fail(args):
        raise ValueError(f"gap must be > 0, got {np.float64(-1.2e-08)!r} and {np.int64(3)!r}")

    monkeypatch.setattr(cr, "_coefficients", fail)
    rc, _, err = _run(capsys, ["rom", "coefficients"])
    assert rc == 2 and err.strip() == "deafm: error: gap must be > 0, got -1.2e-08 and 3"
    assert plain("np.float64(1.5) np.complex128((1+2j))") == "1.5 (1+2j)"


def test_keyboard_interrupt_exits_130_with_one_line(capsys, monkeypatch):
    import deafm_rom.cli_rom as cr

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cr, "_coefficients", interrupted)
    rc, out, err = _run(capsys, ["rom", "coefficients"])
    assert rc == 130 and err.strip() == "deafm: interrupted"


def test_a_bug_is_labelled_as_one(capsys, monkeypatch):
    import deafm_rom.cli_rom as cr

    monkeypatch.setattr(cr, "_coefficients", lambda args: {}["missing"])
    rc, _, err = _run(capsys, ["rom", "coefficients"])
    assert rc == 3 and err.startswith("deafm: internal error (KeyError)")


def test_solver_error_diagnostics_make_one_paragraph(capsys, monkeypatch):
    import deafm_rom.cli_rom as cr
    from deafm.errors import SolverError

    def stalls(args):
        raise SolverError("Newton stalled at Z = 1e-09 m", residual_history=[1.0, 0.5, 0.25, 0.2, 0.19, 0.19],
                          last_good_Z_m=np.float64(2e-9), likely_cause="past the jump-to-contact fold")

    monkeypatch.setattr(cr, "_coefficients", stalls)
    rc, _, err = _run(capsys, ["rom", "coefficients"])
    assert rc == 1 and len(err.strip().splitlines()) == 1
    assert err.strip() == ("deafm: solver failure (SolverError): Newton stalled at Z = 1e-09 m. diagnostics: "
                           "residual_history = [..., 0.5, 0.25, 0.2, 0.19, 0.19]; last_good_Z_m = 2e-09. likely cause: "
                           "past the jump-to-contact fold. (rerun with --traceback for the Python stack)")
