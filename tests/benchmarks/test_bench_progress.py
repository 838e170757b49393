"""Cost of the progress callback in the models' loops (skipped by default; run with
``pytest tests/benchmarks --benchmark-only``): ROM simulate without and with a silent Progress."""

import pytest

from deafm import presets
from deafm.progress import Progress
from deafm_rom import ROM


class Null:
    def write(self, s):
        pass

    def flush(self):
        pass


@pytest.mark.parametrize("with_progress", [False, True])
def test_bench_rom_simulate_progress(benchmark, with_progress):
    rom = ROM(presets.paper())

    def run():
        prog = Progress("bench", stream=Null(), delay=0.0, interval=0.1) if with_progress else None
        return rom.simulate(10.0, W0=1e-4, t_eval=2001, progress=prog)

    tr = benchmark(run)
    assert tr.status == 0


def test_bench_progress_call(benchmark):
    p = Progress("bench", stream=Null(), delay=1e9)
    benchmark(p, 0.5)
