"""deafm.validate: the shared argument checks accept what they say and refuse the rest with the
house message ``{name} must be {allowed}, got {value!r}``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from deafm import validate as V


@pytest.mark.parametrize("call, message", [
    (lambda: V.positive("t_end", 0.0), "t_end must be a finite number > 0, got 0.0"),
    (lambda: V.positive("dt", math.inf), "dt must be a finite number > 0, got inf"),
    (lambda: V.positive("dt", True), "dt must be a finite number > 0, got True"),  # a bool is not a number
    (lambda: V.positive("dt", "1"), "dt must be a finite number > 0, got '1'"),
    (lambda: V.nonneg("C", -1e-300), "C must be a finite number >= 0, got -1e-300"),
    (lambda: V.finite("phase", math.nan, "finite"), "phase must be finite, got nan"),
    (lambda: V.number("rtol", 1.0, "a number in [0, 1)", lo=0.0, hi=1.0, hi_open=True), "rtol must be a number in [0, 1), got 1.0"),
    (lambda: V.number("x", 0.0, "in (0, 1]", lo=0.0, hi=1.0, lo_open=True), "x must be in (0, 1], got 0.0"),
    (lambda: V.number("max_step", math.nan, "a number > 0", lo=0.0, lo_open=True, finite=False), "max_step must be a number > 0, got nan"),
    (lambda: V.integer_at_least("n", 2.0, 2), "n must be an integer >= 2, got 2.0"),
    (lambda: V.integer_at_least("n", np.bool_(True), 0), "n must be an integer >= 0, got "),
    (lambda: V.integer_at_least("k", 5, 1, most=4), "k must be an integer in [1, 4], got 5"),
    (lambda: V.flag("energy", 1), "energy must be True or False, got 1"),
    (lambda: V.one_of("scheme", "x", ("a", "b")), "scheme must be one of ('a', 'b'), got 'x'"),
    (lambda: V.one_of("scheme", [1], ("a", "b")), "scheme must be one of ('a', 'b'), got [1]"),  # unhashable
    (lambda: V.finite_array("a", [1.0, math.inf]), "a must be finite, got [1.0, inf]"),
    (lambda: V.finite_array("a", "abc"), "a must be a finite real number or array, got 'abc'"),
    (lambda: V.finite_array("a", [1j]), "a must be a finite real number or array, got [1j]"),
    (lambda: V.callable_or_none("progress", 3), "progress must be None or a callable, got 3"),
])
def test_a_refusal_names_the_parameter_its_value_and_what_is_allowed(call, message):
    with pytest.raises(ValueError) as exc:
        call()
    assert str(exc.value).startswith(message), str(exc.value)


def test_what_is_accepted_comes_back_typed():
    assert V.positive("x", np.float32(2.5)) == 2.5 and type(V.positive("x", 3)) is float
    assert V.positive("x", np.array(2.0)) == 2.0  # a 0-d array holds a scalar
    assert V.number("m", math.inf, "x", lo=0.0, lo_open=True, finite=False) == math.inf
    assert V.number("r", 0.0, "x", lo=0.0, hi=1.0, hi_open=True) == 0.0  # a closed end is inside
    assert V.integer_at_least("n", np.int64(4), 2, most=4) == 4 and type(V.integer_at_least("n", np.int64(4), 2)) is int
    assert V.flag("f", np.bool_(False)) is False
    assert V.one_of("s", "b", ("a", "b")) == "b"
    np.testing.assert_array_equal(V.finite_array("a", [1, 2]), [1.0, 2.0])
    assert V.callable_or_none("p", None) is None and V.callable_or_none("p", print) is print
