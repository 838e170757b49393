"""deafm -- the shared core beneath the DE-AFM models.

The floors of the project are

* :mod:`deafm` (this package): parameters and presets (:mod:`.params`, :mod:`.presets`), the
  mode shapes and lifting function (:mod:`.shapes`), the force laws (:mod:`.model`), the result
  types (:mod:`.results`), atomic I/O (:mod:`.io`), pseudo-arclength continuation
  (:mod:`.continuation`), signal analysis (:mod:`.signals`), plotting (:mod:`.plots`), the model
  contract both models satisfy (:mod:`.api`) and the ``deafm`` command dispatcher (:mod:`.cli`);
* :mod:`deafm_rom` (the paper's reduced-order model) and :mod:`deafm_fe` (the finite-element
  reference), which import from here and never from each other;
* :mod:`verification`, which compares the two.

No module here imports a floor above it (``tests/test_layers.py`` scans the imports).
"""

from . import presets
from ._version import __version__
from .api import CantileverModel
from .constants import BETA_1, CONTACT_GAP
from .params import Nondim, Params
from .results import Equilibrium, Event, StaticCurve, Trajectory
from .shapes import Modes, cantilever_beta, lifting_function



def sweep(task, grid, **kwargs):
    """Parameter sweep -> ``xarray.Dataset``; see :func:`deafm.sweeps.engine.sweep` (imported on
    first use, so that ``import deafm`` does not load xarray)."""
    from .sweeps import sweep as _sweep

    return _sweep(task, grid, **kwargs)


__all__ = [
    "sweep", "Params", "Nondim", "presets", "Modes", "cantilever_beta", "lifting_function", "CONTACT_GAP", "BETA_1",
    "Event", "Trajectory", "StaticCurve", "Equilibrium", "CantileverModel", "__version__",
]

from . import atlas  # noqa: E402 - deafm.atlas(...) is the callable module deafm.atlas (run_atlas)

__all__ += ["atlas"]
