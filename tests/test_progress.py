"""deafm.progress: silent for short runs, throttled, off when not asked for; wired into the models."""

import io

import numpy as np
import pytest

from deafm import presets
from deafm import progress as pg
from deafm.cli import main
from deafm_fe import BeamFE
from deafm_rom import ROM


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_progress_is_silent_before_the_delay_then_throttled():
    clock, out = Clock(), io.StringIO()
    p = pg.Progress("run", stream=out, delay=2.0, interval=0.5, clock=clock)
    for k in range(100):  # 1.98 s of calls: nothing
        clock.t = 0.02 * k
        p(k / 1000)
    assert out.getvalue() == ""
    for k in range(100, 200):  # 2.0 .. 3.98 s, one line per 0.5 s at most: 4 updates
        clock.t = 0.02 * k
        p(k / 200)
    assert out.getvalue().count("\r") == 4 and "run:  50.0% (2.0 s)" in out.getvalue()
    p(7.0)  # clamped
    p.close()
    assert out.getvalue().endswith("run: done (4.0 s)\n")
    p2 = pg.Progress("short", stream=out, clock=clock)
    p2.close()  # never shown: close writes nothing
    assert "short" not in out.getvalue()


class Tty(io.StringIO):
    def isatty(self):
        return True


def test_for_run_follows_quiet_progress_and_the_terminal():
    class A:
        quiet = False
        progress = False

    a = A()
    assert pg.for_run(a, "x", stream=io.StringIO()) is None  # not a terminal
    assert isinstance(pg.for_run(a, "x", stream=Tty()), pg.Progress)
    a.progress = True
    assert isinstance(pg.for_run(a, "x", stream=io.StringIO()), pg.Progress)
    a.quiet = True
    assert pg.for_run(a, "x", stream=Tty()) is None


@pytest.mark.parametrize("make", [lambda: ROM(presets.paper()), lambda: BeamFE(presets.paper(), 4)])
def test_models_report_fractions_up_to_one(make):
    seen = []
    tr = make().simulate(0.2, W0=1e-4, progress=seen.append)
    assert tr.status == 0 and len(seen) > 5
    assert 0.0 <= min(seen) and max(seen) == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(ValueError, match="progress must be None or a callable"):
        make().simulate(0.2, W0=1e-4, progress=3)


def test_cli_prints_progress_only_when_asked(capsys, monkeypatch):
    monkeypatch.setattr(pg, "DELAY", 0.0)
    argv = ["fe", "simulate", "--set", "n_elements=4", "--t-end", "0.2"]
    assert main([*argv, "--progress"]) == 0
    err = capsys.readouterr().err
    assert "fe simulate:" in err and "done" in err
    assert main(["--progress", "--quiet", *argv]) == 0  # --quiet wins
    assert capsys.readouterr().err == ""
    assert main(argv) == 0  # stderr is not a terminal under pytest
    assert capsys.readouterr().err == ""
    assert main(["fe", "convergence", "--n-list", "2", "4", "--progress"]) == 0
    assert "fe convergence:" in capsys.readouterr().err


def test_continuation_reports_points_to_the_active_callback():
    import re

    seen = []
    with pg.active(lambda f, detail=None: seen.append((f, detail))):
        curve = ROM(presets.ref42()).static_curve(np.array([0.5e-9, 20e-9]))
    assert pg.current() is None  # restored after the block
    assert all(f is None and re.match(r"^\d+ points, lam = ", d) for f, d in seen)
    counts = [int(d.split()[0]) for _, d in seen]
    assert counts == list(range(1, len(counts) + 1))  # one report per continuation step
    assert 10 < counts[-1] <= curve.Z.size
