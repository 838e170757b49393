"""Every registered tip-sample law (deafm.laws) against its own formula and against calculus.

The generic checks run over :data:`deafm.laws.LAWS`, so a new law is tested as soon as it has an
entry in ``SAMPLES`` (SI parameters that admit it): the scalar fast path against the array form,
central differences of each derivative against the next, the potential's derivative against the
force, the critical gaps against a dense scan for interior extrema, and the validation. The
per-law tests compare with the dimensional formula written here from its source (the reference
would not move if deafm.laws were wrong).
"""

import ast
import math
import pathlib

import numpy as np
import pytest

from deafm import laws, presets

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: SI parameters admitting each law (the paper's lever; a0 = 0.165 nm by default)
SAMPLES = {
    "vdw": dict(),
    "dmt": dict(E_star=3.0e9),
    "hertz": dict(E_star=3.0e9),
    "lj": dict(),
    "dmt_kv": dict(E_star=3.0e9, eta_v=100.0),
}


def _params(name):
    return presets.paper(force_law=name, **SAMPLES[name])


def test_every_registered_law_has_a_sample():
    assert set(SAMPLES) == set(laws.LAWS)


def _gaps(law, a0):
    """Sample gaps on both sides of the kinks, away from them by >= 5 % (central differences),
    and only positive gaps for a singular law."""
    g = a0 * np.array([0.2, 0.55, 0.9, 1.1, 1.6, 2.7, 6.0, 30.0])
    return g[g > 0] if law.singular else g


@pytest.mark.parametrize("name", list(SAMPLES))
def test_scalar_fast_path_equals_the_array_form(name):
    nd = _params(name).nondim
    law = nd.law
    for g in _gaps(law, nd.a0):
        s = law.scalar(float(g))
        for k in range(4):
            a = law.force(g, k)
            # s sqrt(s) against s**1.5 and 1/g products against powers: a few ulps
            assert s[k] == pytest.approx(a, rel=1e-13, abs=1e-300), (name, g, k)


@pytest.mark.parametrize("name", list(SAMPLES))
@pytest.mark.parametrize("k", [0, 1, 2])
def test_derivatives_by_central_differences(name, k):
    nd = _params(name).nondim
    law = nd.law
    for g in _gaps(law, nd.a0):
        h = 1e-5 * nd.a0  # truncation (h / 0.05 a0)^2 ~ 4e-8 relative; round-off ~1e-16 / 1e-5
        fd = (law.force(g + h, k) - law.force(g - h, k)) / (2 * h)
        exact = law.force(g, k + 1)
        assert fd == pytest.approx(exact, rel=1e-5, abs=1e-9 * abs(law.force(g, k)) / nd.a0), (name, g, k)


@pytest.mark.parametrize("name", list(SAMPLES))
def test_potential_is_the_antiderivative(name):
    nd = _params(name).nondim
    law = nd.law
    for g in _gaps(law, nd.a0):
        h = 1e-5 * nd.a0
        dU = (law.potential(g + h) - law.potential(g - h)) / (2 * h)
        assert dU == pytest.approx(law.force(g), rel=1e-6, abs=1e-12 * abs(law.force(g)) + 1e-300), (name, g)


@pytest.mark.parametrize("name", list(SAMPLES))
def test_critical_gaps_hold_the_interior_extrema(name):
    nd = _params(name).nondim
    law = nd.law
    lo = 0.3 * nd.a0 if law.singular else 0.1 * nd.a0
    g = np.linspace(lo, 8.0 * nd.a0, 20001)
    F = law.force(g)
    cand = [lo, 8.0 * nd.a0] + [c for c in law.critical_gaps if lo < c < 8.0 * nd.a0]
    Fc = law.force(np.array(cand))
    # the dense scan finds nothing beyond the candidates (spacing 4e-4 a0: relative 1e-6 slack)
    span = F.max() - F.min()
    assert F.max() <= Fc.max() + 1e-6 * span and F.min() >= Fc.min() - 1e-6 * span


@pytest.mark.parametrize("name", list(SAMPLES))
def test_kink_function_changes_sign_at_each_kink(name):
    law = _params(name).nondim.law
    for k in law.kinks:
        lo, hi = law.kink_function(0.99 * k)[0], law.kink_function(1.01 * k)[0]
        assert lo * hi < 0
        v, dv = law.kink_function(1.3 * k)
        h = 1e-6 * k
        assert dv == pytest.approx((law.kink_function(1.3 * k + h)[0] - law.kink_function(1.3 * k - h)[0]) / (2 * h),
                                   rel=1e-6)


@pytest.mark.parametrize("name", list(SAMPLES))
def test_in_contact_is_below_the_onset(name):
    law = _params(name).nondim.law
    g = np.array([0.5, 2.0]) * _params(name).nondim.a0
    expect = [True, False] if law.onset is not None else [False, False]
    assert list(law.in_contact(g)) == expect


def test_unknown_law_is_refused_with_the_registered_names():
    with pytest.raises(ValueError, match=r"force_law must be one of \('vdw', 'dmt'"):
        presets.paper(force_law="hooke")


@pytest.mark.parametrize("name", [n for n in SAMPLES if "E_star" in laws.LAWS[n].fields])
def test_contact_laws_need_a_modulus_and_some_a_start_out_of_contact(name):
    with pytest.raises(ValueError, match=f"E_star must be > 0 with force_law='{name}'"):
        presets.paper(force_law=name)
    if laws.LAWS[name].Z_above_onset:
        with pytest.raises(ValueError, match=f"a0 must be < Z .* with force_law='{name}'"):
            presets.paper(force_law=name, E_star=1e9, a0=1e-6, eta_v=1.0)
    else:  # pressed into the sample at rest: a static indentation
        assert presets.paper(force_law=name, E_star=1e9, a0=1e-6).Z < 1e-6


def test_registering_a_name_twice_is_refused():
    with pytest.raises(ValueError, match="already registered"):
        laws.register(laws.VanDerWaals)


def test_no_force_law_string_test_outside_the_laws_module():
    """The law's name is compared only in deafm/laws.py; solvers ask the law object. The
    independent references (verification/references*.py) are exempt: by the suite's rule they
    may not call deafm.laws, so they choose their closed form by the name."""
    offenders = []
    for path in list((ROOT / "src").rglob("*.py")) + list((ROOT / "verification" / "cases").rglob("*.py")):
        if path.name == "laws.py":
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare):
                sides = [node.left, *node.comparators]
                if any(isinstance(s, ast.Attribute) and s.attr == "force_law" for s in sides) and \
                        any(isinstance(s, ast.Constant) and isinstance(s.value, str) for s in sides):
                    offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders, offenders


# -- per-law formulas, dimensional (SI), from their sources -----------------------------------

def _si(p, F):
    return float(p.force_to_newtons(F))


def test_hertz_is_the_hertz_sphere_without_adhesion():
    p = _params("hertz")
    law = p.nondim.law
    for delta in (1e-12, 0.3e-9, 2e-9):  # indentation (m)
        D = p.a0 - delta
        exact = -(4.0 / 3.0) * p.E_star * math.sqrt(p.R) * delta**1.5  # Johnson (1985) Eq. 4.23
        assert _si(p, law.force(D / p.L)) == pytest.approx(exact, rel=1e-12)
    assert law.force(np.array([p.a0, 2 * p.a0, 50 * p.a0]) / p.L).tolist() == [0.0, 0.0, 0.0]


def test_lennard_jones_is_the_integrated_6_12_sphere_plane_force():
    p = _params("lj")
    law = p.nondim.law
    sigma = 30.0 ** (1.0 / 6.0) * p.a0  # F = 0 at D^6 = sigma^6 / 30
    for D in (0.12e-9, p.a0, 0.4e-9, 3e-9):
        exact = p.H * p.R / (6.0 * D**2) - p.H * p.R * sigma**6 / (180.0 * D**8)  # Israelachvili Ch. 13
        # abs: at D = a0 the two terms cancel; sigma^6 / 30 = a0^6 only to rounding
        assert _si(p, law.force(D / p.L)) == pytest.approx(exact, rel=1e-12, abs=1e-13 * p.H * p.R / (6.0 * D * D))
    # the attraction peaks where F' = 0: D^6 = 4 a0^6
    assert law.critical_gaps[0] == pytest.approx(4.0 ** (1 / 6) * p.a0 / p.L, rel=1e-15)
    assert law.force(law.critical_gaps[0], 1) == pytest.approx(0.0, abs=1e-12 * abs(law.force(2 * law.a0, 1)))
    with pytest.raises(ValueError, match="gap"):
        law.force(0.0)
    with pytest.raises(ValueError, match="H must be > 0 with force_law='lj'"):
        presets.paper(force_law="lj", H=0.0)


@pytest.mark.parametrize("name", list(SAMPLES))
def test_rate_part_scalar_array_and_derivatives(name):
    nd = _params(name).nondim
    law = nd.law
    for g in _gaps(law, nd.a0):
        for gd in (-0.3, 0.0, 0.7):
            s, a = law.rate_scalar(float(g), gd), law.rate_force(g, gd)
            assert s == pytest.approx(tuple(float(x) for x in a), rel=1e-14, abs=1e-300)
            h, hd = 1e-6 * nd.a0, 1e-6
            dg = (law.rate_scalar(g + h, gd)[0] - law.rate_scalar(g - h, gd)[0]) / (2 * h)
            dd = (law.rate_scalar(g, gd + hd)[0] - law.rate_scalar(g, gd - hd)[0]) / (2 * hd)
            scale = abs(s[0]) / nd.a0 + abs(s[1]) + 1e-300
            assert dg == pytest.approx(s[1], rel=1e-5, abs=1e-9 * scale)
            assert dd == pytest.approx(s[2], rel=1e-8, abs=1e-300)
    if not law.dissipative:
        assert law.rate_scalar(0.5 * nd.a0 if not law.singular else 2 * nd.a0, 1.0) == (0.0, 0.0, 0.0)


def test_kelvin_voigt_is_minus_eta_sqrt_R_delta_times_the_indentation_rate():
    p = _params("dmt_kv")
    law = p.nondim.law
    T = p.time_scale
    for delta, ddelta in ((0.1e-9, 1e-3), (1e-9, -2e-2)):  # m, m/s
        D = p.a0 - delta
        exact = -p.eta_v * math.sqrt(p.R * delta) * ddelta  # towards the sample (Garcia et al. 2006)
        gdot = -ddelta * T / p.L  # nondimensional dg/dt
        assert _si(p, law.rate_scalar(D / p.L, gdot)[0]) == pytest.approx(exact, rel=1e-12)
    assert law.rate_scalar(2 * law.a0, 1.0) == (0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="eta_v must be > 0 with force_law='dmt_kv'"):
        presets.paper(force_law="dmt_kv", E_star=1e9)
