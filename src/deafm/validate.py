"""Argument checks, written once: each returns the value it accepted (typed) or raises
:class:`ValueError` with the house message ``{name} must be {allowed}, got {value!r}`` -- the
parameter's name, its value and what is allowed.

A number is a Python or numpy int or float (or a 0-d numpy array of one), never a bool.
``allowed`` words what is accepted when the default wording says too little (``"a finite number > 0 (metres)"``).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["reject", "number", "finite", "positive", "nonneg", "integer_at_least", "flag", "one_of",
           "finite_array", "callable_or_none"]


def reject(name: str, value, allowed: str) -> ValueError:
    """The house error: ``{name} must be {allowed}, got {value!r}`` (to raise)."""
    return ValueError(f"{name} must be {allowed}, got {value!r}")


def _real(value) -> bool:
    if isinstance(value, np.ndarray) and value.ndim == 0:  # a numpy 0-d array holds a scalar
        return value.dtype.kind in "iuf"
    return not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, float, np.integer, np.floating))


def number(name: str, value, allowed: str, lo: float = -math.inf, hi: float = math.inf, *,
           lo_open: bool = False, hi_open: bool = False, finite: bool = True) -> float:
    """A real number in the interval from ``lo`` to ``hi`` (ends included unless ``lo_open`` /
    ``hi_open``), finite unless ``finite=False`` (never NaN), as a float."""
    ok = _real(value) and not math.isnan(value) and (math.isfinite(value) or not finite)
    ok = ok and (value > lo if lo_open else value >= lo) and (value < hi if hi_open else value <= hi)
    if not ok:
        raise reject(name, value, allowed)
    return float(value)


def finite(name: str, value, allowed: str = "a finite real number") -> float:
    return number(name, value, allowed)


def positive(name: str, value, allowed: str = "a finite number > 0") -> float:
    return number(name, value, allowed, lo=0.0, lo_open=True)


def nonneg(name: str, value, allowed: str = "a finite number >= 0") -> float:
    return number(name, value, allowed, lo=0.0)


def integer_at_least(name: str, value, least: int, allowed: str | None = None, most: int | None = None) -> int:
    """A Python or numpy integer (not a bool, not a float) >= ``least`` (and <= ``most``), as an int."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < least \
            or (most is not None and value > most):
        raise reject(name, value, allowed or (f"an integer >= {least}" if most is None
                                              else f"an integer in [{least}, {most}]"))
    return int(value)


def flag(name: str, value) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise reject(name, value, "True or False")
    return bool(value)


def one_of(name: str, value, choices, allowed: str | None = None):
    """``value`` when it is one of ``choices`` (compared as given: an unhashable value is refused)."""
    try:
        ok = value in tuple(choices)
    except TypeError:
        ok = False
    if not ok:
        raise reject(name, value, allowed or f"one of {tuple(choices)!r}")
    return value


def finite_array(name: str, value, allowed: str = "a finite real number or array") -> np.ndarray:
    """A real scalar or array (else ``allowed``) with every entry finite (else "finite"), as a float array."""
    try:
        if np.iscomplexobj(value) or np.asarray(value).dtype == bool:
            raise TypeError
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise reject(name, value, allowed) from None
    if not np.all(np.isfinite(a)):
        raise reject(name, value, "finite")
    return a


def callable_or_none(name: str, value, allowed: str = "None or a callable"):
    if value is not None and not callable(value):
        raise reject(name, value, allowed)
    return value
