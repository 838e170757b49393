"""Params, presets and the nondimensional groups of Eq. 18."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from deafm import Params, presets
from deafm.cli_common import parse_set


def test_paper_preset_matches_section4():
    p = presets.paper()
    # Section 4 as printed
    assert (p.L, p.b, p.d, p.mu, p.Z) == (60e-6, 10e-6, 0.65e-6, 1e9, 60e-9)
    assert p.ell == pytest.approx(1.2e-6, rel=1e-15) and p.phi_dc == 100.0 and p.c == 0.0


def test_ref42_section_properties_are_the_printed_ones():
    p = presets.ref42()
    # the printed I, A and E*I of Section 7 (exact up to round-off of the sqrt)
    assert p.I == pytest.approx(3.57e-23, rel=1e-13)
    assert p.A == pytest.approx(7.2e-11, rel=1e-13)
    assert 52 * p.mu * p.I == pytest.approx(170e9 * 3.57e-23, rel=1e-13)
    nd = p.nondim
    assert nd.eta2 == 0.0 and nd.beta1 == 0.0 and nd.V == 0.0


def test_nondim_groups_against_hand_values():
    nd = presets.paper().nondim
    # hand-computed from Section 4 numbers: A = 6.5e-12 m^2, I = 10e-6 * 0.65e-6^3 / 12
    I = 10e-6 * 0.65e-6**3 / 12
    assert nd.eta1 == 52.0
    assert nd.eta2 == pytest.approx(2 * 6.5e-12 * (1.2e-6) ** 2 / I, rel=1e-12)
    assert nd.beta1 == pytest.approx(306 * 6.5e-12 * (60e-6) ** 2 / I, rel=1e-12)
    assert nd.eta3 == pytest.approx(2.96e-19 * 10e-9 / (6 * 1e9 * I), rel=1e-12)
    assert nd.V == pytest.approx(17.7e-12 / 1e9 * (100 / 0.65e-6) ** 2, rel=1e-12)
    assert nd.Z == pytest.approx(1e-3, rel=1e-12)


def test_voltage_is_eq40():
    p = presets.paper(phi_ac=20.0, Omega=5.0)
    nd = p.nondim
    t = np.linspace(0, 3, 17)
    eq40 = nd.V_DC * (1 + nd.V_AC * np.cos(nd.Omega * t)) ** 2
    np.testing.assert_allclose(nd.voltage(t), eq40, rtol=1e-13)
    # the rate against a central difference (error ~ h^2 * V''' ~ 1e-10 relative at h = 1e-5)
    h = 1e-5
    np.testing.assert_allclose(nd.voltage_rate(t), (nd.voltage(t + h) - nd.voltage(t - h)) / (2 * h),
                               rtol=1e-7, atol=1e-12 * nd.V_DC)
    # defined at phi_dc = 0 (pure AC), where V_AC of Eq. 41 is not
    nd0 = p.replace(phi_dc=0.0).nondim
    assert np.all(np.isfinite(nd0.voltage(t))) and nd0.voltage(0.0) == pytest.approx(nd.V_DC * 0.04)


def test_time_scale_gives_the_classical_first_frequency():
    # omega_1 = 1.8751^2 sqrt(EI / (rho A L^4)) for a bare cantilever (Blevins, Table 8-1), EI = 52 mu I + 2 mu A ell^2
    p = presets.paper()
    beta1 = 1.8751040687119611
    omega_nd = math.sqrt(p.nondim.eta) * beta1**2
    omega_si = beta1**2 * math.sqrt(p.EI / (p.rho * p.A * p.L**4))
    assert float(p.to_rad_per_s(omega_nd)) == pytest.approx(omega_si, rel=1e-13)
    assert float(p.to_hz(omega_nd)) == pytest.approx(omega_si / (2 * math.pi), rel=1e-13)


def test_damping_conversion_is_eq18():
    p = presets.paper()
    c_d = 1e-3
    expected = c_d * p.L**4 / (p.mu * p.I) * math.sqrt(p.mu * p.I / (p.rho * p.A * p.L**4))
    assert p.damping_from_si(c_d) == pytest.approx(expected, rel=1e-13)


@pytest.mark.parametrize(
    "field, value, fragment",
    [("L", 0.0, "L must be > 0"), ("d", -1e-6, "d must be > 0"), ("Z", 0.0, "Z must be > 0"),
     ("H", -1.0, "H must be >= 0"), ("ell", -1e-9, "ell must be >= 0"), ("c", -0.1, "c must be >= 0"),
     ("mu", float("nan"), "mu must be finite"), ("phi_dc", float("inf"), "phi_dc must be finite"),
     ("rho", "1000", "rho must be a real number"), ("stretching", 1, "stretching must be True or False")],
)
def test_invalid_values_are_named(field, value, fragment):
    with pytest.raises(ValueError, match=fragment):
        presets.paper().replace(**{field: value})


def test_unknown_field_is_named():
    with pytest.raises(ValueError, match="unknown parameter.*'E'"):
        presets.paper().replace(E=170e9)


def test_replace_leaves_original_untouched():
    p = presets.paper()
    q = p.replace(phi_dc=50.0)
    assert p.phi_dc == 100.0 and q.phi_dc == 50.0


def test_cli_set_parsing():
    assert parse_set(["phi_dc=50", "stretching=false"]) == {"phi_dc": 50.0, "stretching": False}
    with pytest.raises(ValueError, match="unknown parameter 'foo'"):
        parse_set(["foo=1"])
    with pytest.raises(ValueError, match="phi_dc must be a number"):
        parse_set(["phi_dc=abc"])
    with pytest.raises(ValueError, match="preset must be one of"):
        presets.get("nope")


@settings(max_examples=50, deadline=None)
@given(st.floats(min_value=1e-9, max_value=1.0), st.floats(min_value=-1e3, max_value=-1e-12))
def test_positive_fields_accept_positive_and_reject_negative(good, bad):
    p = presets.paper()
    for name in ("L", "b", "d", "R", "Z"):
        assert getattr(p.replace(**{name: good}), name) == good
        with pytest.raises(ValueError, match=name):
            p.replace(**{name: bad})
