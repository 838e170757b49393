"""The one periodic seam of a model: ``periodic_system()``, and the verbs written once on it.

A model (the ROM, the FE beam, a future beam model) supplies

* ``params`` -- its :class:`deafm.params.Params`;
* ``periodic_system(params=None, **options)`` -- a second-order system of :mod:`.protocol` at
  ``params`` (default: the model's own), the model's own ``options`` (listed in
  ``periodic_options``; e.g. the ROM's ``model="full"|"cubic"``) choosing its equations;
* ``periodic_label`` -- a short description for results (e.g. "FE (32 elements, paper)");
* ``continuation_parameters`` -- the Params fields ``continuation`` may trace in.

and inherits :class:`PeriodicVerbs`, whose verbs call the engine of this package once for every
model. :class:`PeriodicModel` is the Protocol both models satisfy (``tests/periodic``).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from deafm.params import Params

__all__ = ["PeriodicModel", "PeriodicVerbs"]


@runtime_checkable
class PeriodicModel(Protocol):
    """A model with the periodic verbs (ROM or FE): what :mod:`deafm.periodic.cli` and the sweeps call."""

    params: Params
    periodic_options: tuple
    periodic_label: str
    continuation_parameters: tuple

    def periodic_system(self, params=None, **options): ...

    def periodic_orbit(self, Omega, **options): ...

    def frequency_response(self, Omega_range, **options): ...

    def continuation(self, parameter, value_range, **options): ...

    def approach_curve(self, Z, **options): ...

    def stability_chart(self, *, Omega, phi_ac, **options): ...

    def frequency_shift(self, Z, amplitude, **options): ...

    def nnm_backbone(self, amplitudes, *, harmonics=5, n_samples=None, **options) -> np.ndarray: ...


class PeriodicVerbs:
    """The periodic verbs of a model, in terms of its ``periodic_system()`` (module docstring).

    Every verb takes the model's own ``periodic_options`` as keywords (passed to
    ``periodic_system``) beside the engine's options of :mod:`.api`, :mod:`.approach`,
    :mod:`.chart`, :mod:`.fmshift` and :mod:`.backbone`.
    """

    #: keyword options of ``periodic_system`` (the model's own; the rest go to the engine)
    periodic_options: tuple = ()
    #: the Params fields (of deafm.periodic.branches.PARAMETERS) the model's periodic system changes
    #: in place (``at``) without rebuilding what depends on the others (Galerkin tensors, assembled
    #: matrices): what ``continuation`` takes; each model lists its own
    continuation_parameters: tuple = ()

    def periodic_system(self, params=None, **options):  # pragma: no cover - supplied by the model
        raise NotImplementedError(f"{type(self).__name__} must supply periodic_system()")

    def _system(self, options: dict, params=None):
        own = {k: options.pop(k) for k in self.periodic_options if k in options}
        return self.periodic_system(params, **own)

    def periodic_orbit(self, Omega, **options):
        """One periodic response at Omega (HB or shooting); see :func:`deafm.periodic.api.periodic_orbit`."""
        from .api import periodic_orbit

        return periodic_orbit(self._system(options), Omega, **options)

    def frequency_response(self, Omega_range, **options):
        """The branch of periodic orbits over ``Omega_range`` = (lo, hi), a :class:`deafm.periodic.results.Branch`;
        see :func:`deafm.periodic.api.frequency_response`."""
        from .api import frequency_response

        return frequency_response(self._system(options), Omega_range, **options)

    def continuation(self, parameter, value_range, **options):
        """The branch in a continuation parameter (``deafm.periodic.branches.parameters()``); see
        :func:`deafm.periodic.api.continuation`."""
        from .api import continuation

        if parameter not in self.continuation_parameters:
            raise ValueError(f"parameter must be one of {self.continuation_parameters} (the Params fields "
                             f"{self.periodic_label} continues in without rebuilding), got {parameter!r}")
        return continuation(self._system(options), parameter, value_range, **options)

    def approach_curve(self, Z, **options):
        """Amplitude-modulation approach curve (the orbit continued in Z, folds, stability, the
        approach/retract paths) over Z = (Z_far, Z_near) or an array of separations (m); an
        :class:`deafm.periodic.approach_result.ApproachCurve`. See :func:`deafm.periodic.approach.approach_curve`."""
        from .approach import approach_curve

        return approach_curve(self._system(options), Z, **options)

    def stability_chart(self, *, Omega, phi_ac, **options):
        """Floquet stability chart of the static equilibrium over (Omega, phi_ac); see
        :func:`deafm.periodic.chart.stability_chart`."""
        from .chart import stability_chart

        return stability_chart(self._system(options), Omega, phi_ac, parameter="phi_ac", **options)

    def frequency_shift(self, Z, amplitude, **options):
        """FM-AFM frequency shift Delta omega(Z, amplitude) of the undamped, unforced orbit against
        the orbit without the tip force, with the first-order formula; the model is re-built at each
        Z (``periodic_system(params)``). See :func:`deafm.periodic.fmshift.frequency_shift`."""
        from .fmshift import frequency_shift

        own = {k: options.pop(k) for k in self.periodic_options if k in options}
        return frequency_shift(lambda p: self.periodic_system(p, **own), self.params, Z, amplitude,
                               model=self.periodic_label, **options)

    def nnm_backbone(self, amplitudes, *, harmonics=5, n_samples=None, **options) -> np.ndarray:
        """Frequency (nondimensional) of the free, undamped orbits against the tip amplitude (half
        peak-to-peak, m): the nonlinear normal mode of the first bending mode about the DC static
        state (c = 0, phi_ac = 0 and y_base = 0 are imposed); ndarray of ``amplitudes``' shape. See
        :func:`deafm.periodic.backbone.backbone_orbits`."""
        from .backbone import backbone_orbits

        a = np.asarray(amplitudes, dtype=float)
        if a.size == 0 or not np.all(np.isfinite(a)) or np.any(a <= 0):
            raise ValueError(f"amplitudes must be finite tip amplitudes > 0 in metres, got {amplitudes!r}")
        s = self._system(options, self.params.replace(c=0.0, phi_ac=0.0, y_base=0.0))
        if options:
            raise ValueError(f"nnm_backbone: unknown option(s) {sorted(options)}; it takes harmonics, "
                             f"n_samples and {list(self.periodic_options)}")
        omega, _ = backbone_orbits(s, a.ravel() / self.params.L, harmonics=harmonics, n_samples=n_samples)
        return omega.reshape(a.shape)
