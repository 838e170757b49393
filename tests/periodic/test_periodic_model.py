"""Both models satisfy deafm.periodic.verbs.PeriodicModel, and a verb returns one type on either."""

import numpy as np
import pytest

from deafm import presets
from deafm.periodic.results import Branch, PeriodicOrbit, StabilityChart
from deafm.periodic.verbs import PeriodicModel, PeriodicVerbs
from deafm_fe import BeamFE
from deafm_rom import ROM

P = presets.paper(phi_ac=20.0)


@pytest.fixture(scope="module")
def models():
    return {"ROM": ROM(P), "FE": BeamFE(P, 8)}


def test_both_models_are_periodic_models(models):
    for name, m in models.items():
        assert isinstance(m, PeriodicModel), name
        assert isinstance(m, PeriodicVerbs), name  # the verbs are written once, inherited
        for verb in ("periodic_orbit", "frequency_response", "continuation", "approach_curve",
                     "stability_chart", "frequency_shift", "nnm_backbone"):
            # no model redefines a verb: each is the one of the core
            assert getattr(type(m), verb) is getattr(PeriodicVerbs, verb), (name, verb)


def test_an_object_without_periodic_system_is_not_a_periodic_model():
    assert not isinstance(object(), PeriodicModel)


def test_a_verb_returns_one_type_on_either_model(models):
    out = {k: m.periodic_orbit(41.0, harmonics=3) for k, m in models.items()}
    assert all(type(o) is PeriodicOrbit for o in out.values())
    # below resonance the orbits are tiny (measured 4.4e-13 m ROM, 6.2e-13 m FE at 8 elements: a
    # ratio 1.42, the ROM's one mode against the beam); a ratio below 2 says both verbs solved the
    # same drive, not one of them a trivial or a diverged orbit
    a = [o.amplitude for o in out.values()]
    assert 0 < min(a) and max(a) < 2 * min(a)
    brs = [m.frequency_response((40.0, 40.2), harmonics=3, max_points=5, switch=False, stability="none")
           for m in models.values()]
    assert all(type(b) is Branch for b in brs)
    phi = np.array([0.0, 20.0])
    charts = [m.stability_chart(Omega=np.array([40.0, 41.0]), phi_ac=phi, n_steps=16) for m in models.values()]
    for ch in charts:
        assert type(ch) is StabilityChart and ch.parameter == "phi_ac"
        assert np.array_equal(ch.values, phi) and ch.max_multiplier.shape == (2, 2)


def test_the_model_options_go_to_periodic_system_only(models):
    rom = models["ROM"]
    assert rom.periodic_system(model="cubic").model == "cubic"
    o = rom.periodic_orbit(41.0, harmonics=3, model="cubic")
    assert o.system.model == "cubic"
    with pytest.raises(TypeError):
        models["FE"].periodic_orbit(41.0, harmonics=3, model="cubic")


def test_periodic_system_at_other_params_is_a_model_at_those_params(models):
    q = P.replace(Z=P.Z * 1.5)
    for name, m in models.items():
        s = m.periodic_system(q)
        assert s.params == q, name
        # at rest (u = 0, no base motion) the gap is Z itself: the system carries the new Z
        assert s.gap(np.zeros(s.n)) * q.L == pytest.approx(q.Z, rel=1e-12), name


def test_continuation_parameters_are_params_fields_and_the_models_own(models):
    import dataclasses

    from deafm.params import Params
    from deafm.periodic.branches import PARAMETERS

    floats = {f.name for f in dataclasses.fields(Params) if f.type in ("float", float)}
    assert set(PARAMETERS) == floats and {"Omega", "Z", "phi_ac", "L", "H"} <= floats
    for name, m in models.items():
        assert set(m.continuation_parameters) <= floats, name
        # H (Hamaker) is a Params field but enters the ROM's lift and the FE's tip law as built:
        # neither model continues in it
        with pytest.raises(ValueError, match=r"parameter must be one of .*'H'"):
            m.continuation("H", (1e-20, 2e-20))
    from deafm.periodic.api import continuation
    from deafm.periodic.examples import Oscillator

    # a system that lists no continuation_parameters: any real Params field, not a string one
    with pytest.raises(ValueError, match=r"parameter must be one of \('L', .*got 'force_law'"):
        continuation(Oscillator(gamma=0.5), "force_law", (0.0, 1.0))
