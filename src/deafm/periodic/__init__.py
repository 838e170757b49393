"""Periodic responses and their stability, written once for any second-order system.

The engine works on the protocol of :mod:`.protocol` (``n``, ``residual``, ``tangents``,
``tip_value``, ``gap``, ``params``, ``Omega``, ``at``, ``static_state``), which the ROM adapter
(:mod:`deafm_rom.periodic`) and the FE adapter (:mod:`deafm_fe.periodic`) satisfy. Modules:

* :mod:`.fourier`   -- real and complex Fourier bases on N time samples (the AFT transforms);
* :mod:`.hb`        -- harmonic balance with alternating frequency/time evaluation, exact Jacobian;
* :mod:`.hill`      -- Hill's method (Floquet exponents of an HB orbit);
* :mod:`.gauss`     -- Gauss-Legendre collocation with exact discrete sensitivities;
* :mod:`.shooting`  -- shooting with the monodromy matrix; monodromy of linear periodic systems;
* :mod:`.floquet`   -- multipliers -> stability verdict and crossing kind;
* :mod:`.branches`  -- pseudo-arclength continuation of HB orbits, bifurcations, branch switching;
* :mod:`.chart`     -- stability (Ince-Strutt) chart of the static equilibrium;
* :mod:`.approach`  -- AM approach curves: the orbit continued in Z, approach/retract paths;
* :mod:`.approach_result` -- ``ApproachCurve``, ``ApproachPath``, ``Jump``;
* :mod:`.ramp`      -- first harmonic per drive period of a Z-ramp history, and its jumps;
* :mod:`.orbits`    -- orbits from solved coefficients (HB, shooting), their multipliers, input checks;
* :mod:`.api`       -- the verbs on a system;
* :mod:`.verbs`     -- `PeriodicModel` and the verbs of a model (`periodic_system()`), written once;
* :mod:`.results`   -- ``PeriodicOrbit``, ``Branch``, ``Bifurcation``, ``StabilityChart``;
* :mod:`.examples`  -- Duffing and Mathieu oscillators and a tip oscillator satisfying the protocol
  (test cases).
"""

from .results import Bifurcation, Branch, PeriodicOrbit, StabilityChart

__all__ = ["PeriodicOrbit", "Branch", "Bifurcation", "StabilityChart"]
