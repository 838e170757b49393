"""No result holding NaN or inf leaves the package: the result constructors refuse it (issue 9)."""

from __future__ import annotations

import numpy as np
import pytest

from deafm import Equilibrium, StaticCurve, Trajectory, presets
from deafm.errors import NonFiniteResult, SolverError


def test_equilibrium_refuses_nan():
    Equilibrium(u=np.zeros(2), tip=0.0, gap=1e-8, stable=True)  # finite: accepted
    with pytest.raises(NonFiniteResult, match=r"Equilibrium\.u holds 1 non-finite"):
        Equilibrium(u=np.array([0.0, np.nan]), tip=0.0, gap=1e-8, stable=True)
    with pytest.raises(NonFiniteResult, match=r"Equilibrium\.gap"):
        Equilibrium(u=np.zeros(1), tip=0.0, gap=np.inf, stable=True)


def test_trajectory_and_curve_refuse_nan():
    t = np.linspace(0, 1, 5)
    ok = dict(t=t, W=np.zeros(5), Wdot=np.zeros(5), tip=np.zeros(5), gap=np.ones(5), event=None,
              params=presets.paper())
    Trajectory(**ok)
    with pytest.raises(NonFiniteResult, match=r"Trajectory\.gap") as info:
        Trajectory(**{**ok, "gap": np.array([1, 1, np.nan, 1, 1.0])})
    assert isinstance(info.value, SolverError) and info.value.diagnostics["field"] == "Trajectory.gap"
    with pytest.raises(NonFiniteResult, match=r"StaticCurve\.delta"):
        StaticCurve(Z=np.ones(2), delta=np.array([1.0, -np.inf]), stable=np.ones(2, bool), folds=[])
