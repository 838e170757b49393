"""deafm_fe -- the finite-element reference model of the DE-AFM cantilever (Eq. 19-20, docs/reference.md#weak-forms).

Cubic Hermite beam elements (scikit-fem ``ElementLineHermite``) in nondimensional form; the
semi-discrete system (:class:`BeamSystem`) carries the residual and exact tangents, and
:class:`BeamFE` exposes the ROM's verbs (equilibrium, frequencies, static_curve, simulate) plus
modes and the critical voltage.
"""

from .beam import BeamFE, ModalResult
from .stability import CriticalVoltage
from .system import FORMULATIONS, BeamSystem

__all__ = ["BeamFE", "BeamSystem", "ModalResult", "CriticalVoltage", "FORMULATIONS"]
