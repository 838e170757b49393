"""Cost of the FM-AFM frequency shift (run with ``pytest tests/benchmarks/test_bench_fmshift.py
--benchmark-only``): a 20-separation x 2-amplitude grid, Z = 12..60 nm, H = 5.

* ``test_rom_fmshift``: the ROM (4 modes) -- bar: under 2 s.
* ``test_fe_fmshift``: the FE (16 elements) -- bar: under 20 s. The FE adapter evaluates its
  tangents sample by sample (no batched kernel), which dominates at this size.
"""

import numpy as np

from deafm import presets
from deafm_fe import BeamFE
from deafm_rom import ROM

P = presets.paper()
Z = np.geomspace(12e-9, 60e-9, 20)
A = [5e-9, 10e-9]


def test_rom_fmshift(benchmark):
    rom = ROM(P, n_modes=4)
    r = benchmark.pedantic(lambda: rom.frequency_shift(Z, A), rounds=3, iterations=1)
    assert r.delta_f_hz.shape == (20, 2) and np.all(r.delta_f_hz < 0)
    assert benchmark.stats.stats.mean < 2.0


def test_fe_fmshift(benchmark):
    fe = BeamFE(P, n_elements=16)
    r = benchmark.pedantic(lambda: fe.frequency_shift(Z, A), rounds=1, iterations=1)
    assert r.delta_f_hz.shape == (20, 2) and np.all(r.delta_f_hz < 0)
    assert benchmark.stats.stats.mean < 20.0
