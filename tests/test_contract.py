"""The shared contract (deafm.api.CantileverModel), driven with the same calls on ROM and BeamFE.

Models: ROM(p) with 1 and 2 modes and BeamFE(p, n_elements=16) in both formulations, at
presets.paper(). Where the two models are compared, the reference is the *other* model (FE for a
ROM, the 2-mode ROM for an FE) of the same formulation; tolerances are from measured differences.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from deafm import Params
from deafm.api import CantileverModel
from deafm.constants import CONTACT_GAP
from deafm.results import Equilibrium, StaticCurve, Trajectory
from deafm_fe import BeamFE
from deafm_rom import ROM, presets

P = presets.paper()
MODELS = {
    "rom1-paper": lambda: ROM(P),
    "rom2-paper": lambda: ROM(P, n_modes=2),
    "fe16-paper": lambda: BeamFE(P, n_elements=16),
    "fe16-variational": lambda: BeamFE(P, n_elements=16, formulation="variational"),
}
_cache: dict = {}


def _get(name):
    if name not in _cache:
        _cache[name] = MODELS[name]()
    return _cache[name]


def _reference(model):
    """An independent model of the same formulation: the FE for a ROM, the 2-mode ROM for an FE."""
    key = ("ref", type(model).__name__, model.formulation)
    if key not in _cache:
        _cache[key] = (BeamFE(P, n_elements=32, formulation=model.formulation) if isinstance(model, ROM)
                       else ROM(P, n_modes=2, formulation=model.formulation))
    return _cache[key]


def _equilibrium(model):
    key = ("eq", id(model))
    if key not in _cache:
        _cache[key] = model.equilibrium()
    return _cache[key]


@pytest.fixture(params=sorted(MODELS))
def model(request):
    return _get(request.param)


def test_models_satisfy_the_protocol(model):
    assert isinstance(model, CantileverModel)
    assert isinstance(model.params, Params) and model.params is P
    assert model.formulation in ("paper", "variational")
    assert isinstance(model.n_dof, int)
    assert model.n_dof == (model.n_modes if isinstance(model, ROM) else 2 * model.n_elements)


def test_not_every_object_is_a_model():
    assert not isinstance(P, CantileverModel)


@pytest.mark.parametrize("verb", ["equilibrium", "frequencies", "static_curve", "simulate", "deflection", "tip"])
def test_signatures_follow_the_protocol(model, verb):
    """Same first parameter, everything after it keyword-only, same defaults as the protocol."""
    ours = list(inspect.signature(getattr(model, verb)).parameters.values())
    proto = list(inspect.signature(getattr(CantileverModel, verb)).parameters.values())[1:]  # drop self
    assert ours[0].name == proto[0].name and ours[0].default == proto[0].default
    assert ours[0].kind == inspect.Parameter.POSITIONAL_OR_KEYWORD
    assert all(q.kind in (q.KEYWORD_ONLY, q.VAR_KEYWORD) for q in ours[1:])
    by_name = {q.name: q for q in ours}
    for q in proto[1:]:
        if q.kind == q.KEYWORD_ONLY:
            assert by_name[q.name].kind == q.KEYWORD_ONLY and by_name[q.name].default == q.default, q.name


def test_positional_extras_raise_type_error(model):
    u = _equilibrium(model).u
    for call in (lambda: model.equilibrium(None, 1e-12), lambda: model.frequencies(1, None),
                 lambda: model.static_curve([1.5e-9, 3e-9], CONTACT_GAP), lambda: model.simulate(0.1, 1e-4),
                 lambda: model.deflection(0.5, u), lambda: model.deflection(0.5, u, 1)):
        with pytest.raises(TypeError):
            call()


def test_equilibrium_types_units_and_tip(model):
    eq = _equilibrium(model)
    assert isinstance(eq, Equilibrium) and eq.u.shape == (model.n_dof,) and eq.stable
    assert isinstance(eq.tip, float) and isinstance(eq.gap, float)
    assert eq.tip + eq.gap == pytest.approx(P.Z, rel=1e-12)  # metres: gap = Z - w(L) (Eq. 10)
    assert model.tip(eq.u) * P.L == pytest.approx(eq.tip, rel=1e-15)
    assert isinstance(model.tip(eq.u), float)
    both = model.tip(np.column_stack([eq.u, -3.0 * eq.u]))
    assert both.shape == (2,) and both[1] == pytest.approx(-3.0 * both[0], rel=1e-14)


def test_static_tip_agrees_across_models(model):
    # measured against a 64-element FE: 1-mode ROM 3.0 % (paper), 2-mode 1.1e-3, FE-16 2e-9
    eq, ref = _equilibrium(model), _equilibrium(_reference(model))
    tol = 0.04 if getattr(model, "n_modes", 2) == 1 else 4e-3
    assert eq.tip == pytest.approx(ref.tip, rel=tol)
    assert 0 < eq.tip < 1e-3 * P.Z  # the DC voltage pulls the tip a fraction of a pm towards the sample


def test_frequencies_types_order_and_agreement(model):
    om = model.frequencies()
    assert isinstance(om, np.ndarray) and om.shape == (1,) and om.dtype == float
    om2 = model.frequencies(2) if model.n_dof >= 2 else om
    # k = 1 and k = 2 may take different eigensolver paths (LAPACK ?sygvx subsets); they agree to the
    # round-off floor of the lowest eigenvalue, eps * lambda_max / lambda_min (4.8e-9 for the 16-element
    # FE, where 2.0e-9 is measured; far below for the ROM), with a factor 4 of margin
    om_all = model.frequencies(model.n_dof)
    floor = 4 * np.finfo(float).eps * float(np.max(np.abs(om_all)) / np.min(np.abs(om_all))) ** 2
    assert np.all(np.diff(om2) > 0) and om2[0] == pytest.approx(om[0], rel=max(floor, 1e-12))
    # ROM vs FE at 100 V: 1.5e-4 (paper), 6e-4 (variational) relative (README)
    assert om[0] == pytest.approx(_reference(model).frequencies(1)[0], rel=1e-3)
    # linearised about the undeflected beam instead: a different (nearby) answer, not the default's
    assert model.frequencies(1, about=np.zeros(model.n_dof))[0] != om[0]


def test_frequencies_about_equilibrium_is_the_default(model):
    eq = _equilibrium(model)
    assert model.frequencies(1, about=eq.u)[0] == pytest.approx(model.frequencies(1)[0], rel=1e-9)


def test_deflection_tip_and_derivatives(model):
    eq = _equilibrium(model)
    u = eq.u
    w = model.deflection(np.array([0.0, 0.5, 1.0]), u=u)
    assert isinstance(w, np.ndarray) and w.shape == (3,)
    scale = abs(model.tip(u))
    assert abs(w[0]) <= 1e-12 * scale  # clamped
    assert model.deflection(1.0, u=u)[0] == pytest.approx(model.tip(u), rel=1e-12, abs=1e-14 * scale)
    assert model.deflection(1.0)[0] == pytest.approx(model.tip(u), rel=1e-10)  # default: equilibrium
    # k-th derivative against a central difference of the (k-1)-th, inside elements of the FE mesh
    x, h = np.array([0.3, 0.55, 0.8]), 1e-5
    for k in (1, 2):
        d = model.deflection(x, u=u, k=k)
        fd = (model.deflection(x + h, u=u, k=k - 1) - model.deflection(x - h, u=u, k=k - 1)) / (2 * h)
        big = np.max(np.abs(model.deflection(np.linspace(0, 1, 41), u=u, k=k)))
        assert big > 0
        np.testing.assert_allclose(d, fd, rtol=0, atol=1e-6 * big)
    for bad in (dict(k=3), dict(k=-1)):
        with pytest.raises(ValueError, match="k"):
            model.deflection(0.5, u=u, **bad)
    with pytest.raises(ValueError, match="x"):
        model.deflection(1.5, u=u)


def test_simulate_from_an_amplitude(model):
    eq = _equilibrium(model)
    tr = model.simulate(0.2, W0=1e-4)
    assert isinstance(tr, Trajectory) and tr.status == 0 and tr.t[-1] == pytest.approx(0.2)
    # one first-mode period is 2 pi / 41 = 0.153: the run passes through a full swing; the
    # amplitude stays the initial one (weakly nonlinear, undamped to 1e-4 over 0.2)
    assert np.max(np.abs(tr.W)) == pytest.approx(1e-4, rel=1e-3)
    assert tr.W[0] == pytest.approx(1e-4, rel=1e-2)
    # metres: W = 1e-4 moves the tip by |phi_1(1)| W L = 2e-4 L, far from the equilibrium's tip
    assert np.max(np.abs(tr.tip - eq.tip)) == pytest.approx(2e-4 * P.L, rel=2e-2)
    np.testing.assert_allclose(tr.gap + tr.tip, P.Z, rtol=1e-12)


def test_simulate_without_w0_stays_at_the_equilibrium(model):
    eq = _equilibrium(model)
    tr = model.simulate(0.2)
    assert tr.status == 0 and tr.t[-1] == pytest.approx(0.2)
    assert np.max(np.abs(tr.tip - eq.tip)) <= 1e-6 * abs(eq.tip)
    assert np.max(np.abs(tr.Wdot)) <= 1e-6 * abs(eq.tip / P.L)
    with pytest.raises(ValueError, match="Wdot0"):
        model.simulate(0.2, Wdot0=1e-3)


def test_unsupported_options_raise_value_error(model):
    foreign = ({"dt": 1e-3}, {"w0": lambda x: 0 * x}, {"scheme": "Radau"}, {"rho_inf": 0.5}) \
        if isinstance(model, ROM) else ({"model": "cubic"}, {"method": "BDF"}, {"t_eval": 11},
                                         {"keep_vac2": True})
    for opt in foreign + ({"bogus": 1},):
        (name,) = opt
        with pytest.raises(ValueError, match=name):
            model.simulate(0.1, W0=1e-4, **opt)


def test_static_curve_types_units_and_fold(model):
    Z = np.array([1.5e-9, 3e-9])
    sc = model.static_curve(Z)
    assert isinstance(sc, StaticCurve) and sc.Z.shape == sc.delta.shape == sc.stable.shape
    assert np.all(sc.Z >= Z[0] * (1 - 1e-12)) and np.all(sc.Z <= Z[1] * (1 + 1e-12))  # metres
    assert np.all(sc.delta > 0) and np.all(sc.delta < sc.Z)
    assert sc.stable[0] and len(sc.folds) == 1
    (Zf, _), = sc.folds
    # measured against the FE-16 fold 1.9646 nm: 1-mode ROM 1.0 %, 2-mode 3.7e-4
    ref = _reference(model) if isinstance(model, ROM) else None
    if ref is not None:
        key = ("sc", id(ref))
        if key not in _cache:
            _cache[key] = ref.static_curve(Z)
        (Zr, _), = _cache[key].folds
        assert Zf == pytest.approx(Zr, rel=0.02 if model.n_modes == 1 else 2e-3)
    else:
        assert 1.8e-9 < Zf < 2.2e-9


def test_equilibrium_tol_has_one_meaning(model):
    """``tol`` is a relative force residual on both models (deafm.api): from a guess that is the
    equilibrium scaled by (1 + delta), both report a first relative residual of about delta (the
    residual is ~ K_t u delta, the force scale ~ |K u|) -- measured 0.84-1.00 delta on all four --
    so a tol above it accepts the guess untouched and a tol below it iterates."""
    delta = 1e-6
    guess = _equilibrium(model).u * (1 + delta)
    loose = model.equilibrium(guess, tol=3 * delta)
    rel0 = loose.info["relative_residuals"][0]
    assert 0.5 * delta <= rel0 <= 1.5 * delta
    assert loose.info["iterations"] == 0 and np.array_equal(loose.u, guess)
    tight = model.equilibrium(guess, tol=0.3 * delta)
    assert tight.info["iterations"] >= 1 and tight.info["relative_residuals"][-1] <= 0.3 * delta
    assert abs(tight.tip - _equilibrium(model).tip) < abs(loose.tip - _equilibrium(model).tip)
    for bad in (0.0, -1e-3, float("nan")):
        with pytest.raises(ValueError, match="tol"):
            model.equilibrium(tol=bad)


def test_modal_array_W0_is_the_roms_only(model):
    W0 = np.zeros(max(model.n_dof if isinstance(model, ROM) else 2, 1))
    W0[0] = 1e-4
    if isinstance(model, ROM):
        tr = model.simulate(0.01, W0=W0, t_eval=3, method="LSODA", rtol=1e-8)
        np.testing.assert_array_equal(tr.Q[:, 0], W0)
    else:
        with pytest.raises(ValueError, match="W0"):
            model.simulate(0.01, W0=W0)
