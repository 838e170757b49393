"""Params validated as a whole: per-field bounds plus every derived group finite (issue 9, item 2).

Each case of the issue (L = 1e308, d = 1e-300, Z = 1e-300, mu = 1e-300, phi_dc = 1e308 used to
end in OverflowError / ZeroDivisionError inside ``nondim``) must now be a ValueError naming the
field; and any Params that is accepted must have finite groups (a property test over magnitudes
spanning the whole float range).
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from deafm import Params, presets
from deafm.laws import LAWS

FIELDS = ("L", "b", "d", "mu", "ell", "eps", "H", "R", "Z", "rho", "phi_dc", "phi_ac", "y_base", "a0",
          "E_star", "gamma", "eta_v")


@pytest.mark.parametrize("field, value", [("L", 1e308), ("d", 1e-300), ("Z", 1e-300), ("mu", 1e-300),
                                          ("phi_dc", 1e308), ("H", 1e308), ("b", 1e-320)])
def test_issue_cases_are_named_value_errors(field, value):
    with pytest.raises(ValueError, match=rf"\b{field} = "):
        presets.paper().replace(**{field: value})


def _groups_finite(p: Params) -> bool:
    nd = p.nondim
    vals = [getattr(nd, f.name) for f in dataclasses.fields(nd) if f.name not in ("force_law", "law")]
    vals += [getattr(nd.law, f.name) for f in dataclasses.fields(nd.law)]  # the law's own groups
    vals += [p.time_scale, p.EI, nd.eta3 / nd.Z**2]
    return all(math.isfinite(v) for v in vals) and nd.Z > 0 and p.time_scale > 0


@settings(max_examples=200, deadline=None)
@given(field=st.sampled_from(FIELDS), exponent=st.floats(-320, 308), sign=st.sampled_from([1.0, -1.0]),
       law=st.sampled_from(list(LAWS)))
def test_accepted_params_have_finite_groups(field, exponent, sign, law):
    value = sign * 10.0**exponent
    try:
        p = presets.paper(force_law=law, E_star=3e9, gamma=0.05, eta_v=1.0).replace(**{field: value})
    except ValueError as exc:
        assert field in str(exc)  # the message names the offending field
        return
    assert _groups_finite(p), f"{field} = {value!r} accepted with non-finite groups"
