"""deafm_rom -- the paper's extended-Galerkin reduced-order model of the DE-AFM cantilever.

Shared foundation (also used by :mod:`deafm_fe`): :class:`Params` and :mod:`presets`, the
nondimensional groups of Eq. 18, the mode shapes and lifting function (:mod:`shapes`), the force
laws (:mod:`model`) and the result types (:mod:`results`).
"""

from . import presets
from .params import Nondim, Params
from .results import Equilibrium, Event, StaticCurve, Trajectory
from .shapes import Modes, cantilever_beta, g

__version__ = "0.1.0"

__all__ = [
    "Params", "Nondim", "presets", "Modes", "cantilever_beta", "g",
    "Event", "Trajectory", "StaticCurve", "Equilibrium", "__version__",
]

try:  # the ROM proper (its own module); present once implemented
    from .rom import ROM  # noqa: F401

    __all__.append("ROM")
except ModuleNotFoundError as _exc:  # pragma: no cover
    if _exc.name != f"{__name__}.rom":
        raise
