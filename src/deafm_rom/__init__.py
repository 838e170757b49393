"""deafm_rom -- the paper's extended-Galerkin reduced-order model of the DE-AFM cantilever.

``ROM(params, n_modes=1, formulation="paper")`` (:mod:`.rom`): coefficients Y1..Y11 (Eq. 28,
:mod:`.coefficients`), time integration (:mod:`.integrate`), statics (:mod:`.static`) and the
multiple-scales analytics (:mod:`.multiple_scales`). It stands on the shared core :mod:`deafm`;
the core's parameters, presets and result types are re-exported here so that
``from deafm_rom import ROM, presets`` keeps working.
"""

from deafm import Equilibrium, Event, Modes, Nondim, Params, StaticCurve, Trajectory, __version__
from deafm import cantilever_beta, lifting_function, presets

from .rom import ROM

__all__ = [
    "ROM", "Params", "Nondim", "presets", "Modes", "cantilever_beta", "lifting_function",
    "Event", "Trajectory", "StaticCurve", "Equilibrium", "__version__",
]
