"""Named constants used by both models (one definition each).

``CONTACT_GAP`` -- the contact distance (m) at which every time integrator and continuation stops
on the van der Waals law, singular at zero gap (docs/reference.md#e10). 0.165 nm is the
intermolecular distance a0 commonly used with the DMT model of AFM tip-sample contact.

``BETA_1`` -- the first root b_1 of cos b cosh b = -1 (clamped-free beam), to double precision;
:func:`deafm.shapes.cantilever_beta` computes all roots, this one is the value used for default time
steps and frequency scales where a mode-shape object is not at hand.
"""

from __future__ import annotations

__all__ = ["CONTACT_GAP", "BETA_1"]

CONTACT_GAP = 0.165e-9  # m
BETA_1 = 1.8751040687119611  # first clamped-free root, cos b cosh b = -1
