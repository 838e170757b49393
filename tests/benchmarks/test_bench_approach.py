"""Cost of AM approach curves (run with ``pytest tests/benchmarks/test_bench_approach.py --benchmark-only``).

* ``test_rom_approach``: an 80-point ROM approach curve (one mode, full model, HB with H = 9,
  Hill stability at every point) at ``presets.tapping()`` (base drive at resonance, free amplitude
  ~10 nm, "dmt") from Z = 20 nm down to 2 nm, through the bistable window -- bar: under 1 s.
* ``test_fe_approach``: the same 80-point curve on the FE beam (16 elements, H = 9, variational
  monodromy stability at every point) -- bar: under 20 s.

The arclength step is fixed (ds = ds_max = 1/80 of the Z range) so that both trace 80 points.
"""

from deafm import presets
from deafm_fe import BeamFE
from deafm_rom import ROM

Z = (20e-9, 2e-9)
OPTS = dict(harmonics=9, max_points=80, ds=1.0 / 80, ds_max=1.0 / 80)


def test_rom_approach(benchmark):
    rom = ROM(presets.tapping(), n_modes=1)
    ac = benchmark.pedantic(lambda: rom.approach_curve(Z, **OPTS), rounds=3, iterations=1)
    assert len(ac) == 80
    assert benchmark.stats.stats.mean < 1.0


def test_fe_approach(benchmark):
    fe = BeamFE(presets.tapping(), n_elements=16)
    ac = benchmark.pedantic(lambda: fe.approach_curve(Z, **OPTS), rounds=1, iterations=1)
    assert len(ac) == 80
    assert benchmark.stats.stats.mean < 20.0

