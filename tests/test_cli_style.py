"""One command-line style (issue 19): the run options on every subcommand, before or after it with
the same meaning; ``--params`` on every command that takes parameters, ``sweep`` included; model
keys spelled ``--set KEY=VALUE`` by ``rom``, ``fe`` and ``sweep`` alike (as in a sweep's ``--grid``).
In-process through ``deafm.cli.main``; the runs are a few points of the cheapest tasks."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from deafm import presets
from deafm.cli import build_parser, main
from deafm.sweeps import load, sweep

RUN_OPTIONS = {"--quiet", "--progress", "--traceback"}


def _leaves(parser, path=()):
    """(command path, parser) of every subcommand that runs something."""
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    if not subs:
        yield path, parser
        return
    for name, sub in subs[0].choices.items():
        yield from _leaves(sub, (*path, name))


LEAVES = dict(_leaves(build_parser()))


def _options(parser) -> set:
    return {s for a in parser._actions for s in a.option_strings}


def test_the_commands_are_all_there():
    tops = {path[0] for path in LEAVES}
    assert {"rom", "fe", "sweep", "verify"} <= tops, tops
    assert len(LEAVES) >= 20  # rom and fe subcommands, sweep, verify


@pytest.mark.parametrize("path", sorted(LEAVES), ids=" ".join)
def test_every_subcommand_takes_the_run_options(path):
    opts = _options(LEAVES[path])
    assert RUN_OPTIONS <= opts, RUN_OPTIONS - opts
    if path[0] in ("rom", "fe", "sweep"):  # the commands that take parameters
        assert {"--preset", "--params", "--set"} <= opts
        assert not opts & {"--n-modes", "--n-elements", "--formulation"}  # model keys go through --set


@pytest.mark.parametrize("path", [("rom", "simulate"), ("fe", "modes"), ("sweep", "equilibrium", "--model", "rom",
                                                                          "--grid", "Z=4e-8,5e-8", "--out", "x.nc"),
                                  ("verify", "--quick")], ids=lambda p: p[0])
@pytest.mark.parametrize("option", sorted(RUN_OPTIONS))
def test_a_run_option_means_the_same_before_and_after_the_subcommand(path, option):
    parser = build_parser()
    before, after, none = (vars(parser.parse_args(argv)) for argv in ([option, *path], [*path, option], list(path)))
    key = option[2:]
    assert before[key] is True and after[key] is True and none[key] is False
    assert before == after


def _sweep(capsys, tmp_path, name, *extra):
    code = main(["sweep", "equilibrium", "--model", "rom", "--grid", "Z=40e-9,50e-9", "--out", str(tmp_path / name),
                 *extra])
    return code, capsys.readouterr().err


def test_quiet_silences_the_sweeps_progress_wherever_it_is_given(tmp_path, capsys):
    code, err = _sweep(capsys, tmp_path, "a.nc", "--progress")
    assert code == 0 and "points done" in err and "2 points: 2 computed" in err, err  # shown: the test can fail
    code, err = _sweep(capsys, tmp_path, "b.nc")  # captured, not a terminal: no progress, the summary stays
    assert code == 0 and "points done" not in err and "2 points: 2 computed" in err, err
    for i, argv in enumerate((["--quiet", "sweep"], ["sweep", "--quiet"])):
        code = main([*argv, "equilibrium", "--model", "rom", "--grid", "Z=40e-9,50e-9", "--progress",
                     "--out", str(tmp_path / f"q{i}.nc")])
        assert code == 0 and capsys.readouterr().err == ""  # --quiet wins over --progress


def test_sweep_takes_its_base_parameters_from_params(tmp_path, capsys):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"params": {"phi_dc": 123.0, "c": 0.2}}))
    out = tmp_path / "p.nc"
    code, err = _sweep(capsys, tmp_path, "p.nc", "--params", str(f), "--set", "c=0.3")
    assert code == 0, err
    ds = load(out)
    assert float(ds.attrs["param_phi_dc"]) == 123.0 and float(ds.attrs["param_c"]) == 0.3  # --set over the file
    api = sweep("equilibrium", {"Z": [40e-9, 50e-9]}, base=presets.paper(phi_dc=123.0, c=0.3), model="rom",
                progress=None)
    np.testing.assert_array_equal(ds.tip.values, api.tip.values)
    assert not np.array_equal(ds.tip.values, sweep("equilibrium", {"Z": [40e-9, 50e-9]}, model="rom",
                                                   progress=None).tip.values)  # the file changed the answer


def _json(capsys, argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_one_spelling_of_the_model_keys_on_rom_fe_and_sweep(tmp_path, capsys):
    rom = _json(capsys, ["rom", "coefficients", "--set", "n_modes=2", "--set", "formulation=variational"])
    assert (rom["n_modes"], rom["formulation"]) == (2, "variational")
    fe = _json(capsys, ["fe", "modes", "--k", "1", "--set", "n_elements=4", "--set", "formulation=variational"])
    assert (fe["n_elements"], fe["formulation"]) == (4, "variational")
    for model, keys in (("rom", {"n_modes": 2, "formulation": "variational"}),
                        ("fe", {"n_elements": 4, "formulation": "variational"})):
        out = tmp_path / f"{model}.nc"
        sets = [a for k, v in keys.items() for a in ("--set", f"{k}={v}")]
        assert main(["sweep", "frequencies", "--model", model, "--grid", "phi_dc=0,50", "--option", "k=1",
                     "--out", str(out), "--quiet", *sets]) == 0
        assert json.loads(load(out).attrs["model_keys"]) == keys
    # a model key another model has is named, with the keys this one takes
    assert main(["fe", "modes", "--set", "n_modes=2"]) == 2
    err = capsys.readouterr().err
    assert "'n_modes'" in err and "model key of this command: n_elements, formulation" in err, err
    assert main(["rom", "coefficients", "--set", "n_modes=two"]) == 2
    assert "--set n_modes=two: n_modes must be an integer, got 'two'" in capsys.readouterr().err
    for argv in (["rom", "coefficients", "--n-modes", "2"], ["fe", "modes", "--n-elements", "4"]):
        assert main(argv) == 2 and "unrecognized arguments" in capsys.readouterr().err
