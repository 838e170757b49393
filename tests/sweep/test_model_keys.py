"""The sweep's model keys come from the registered models (``construction_keys``), not a closed list."""

import numpy as np
import pytest

from deafm.sweeps import grid, models


def test_model_keys_are_the_models_construction_keys():
    from deafm_fe import BeamFE
    from deafm_rom import ROM

    assert set(grid.MODEL_KEYS) == set(ROM.construction_keys) | set(BeamFE.construction_keys)
    assert models.model_keys("rom") == ("n_modes", "formulation")
    assert grid.key_type("n_elements") is int and grid.key_type("stretching") is bool


@pytest.fixture
def registry(monkeypatch):
    """A third model registered beside the two (the registry is read through these two functions)."""
    class Shell:
        construction_keys = {"n_shells": int, "formulation": str}

    real_load = models.load_model
    monkeypatch.setattr(models, "model_names", lambda: ["fe", "rom", "shell"])
    monkeypatch.setattr(models, "load_model", lambda name: Shell if name == "shell" else real_load(name))
    grid.model_key_types.cache_clear()
    yield Shell
    grid.model_key_types.cache_clear()


def test_a_new_models_key_is_a_typed_sweep_key(registry):
    assert "n_shells" in grid.MODEL_KEYS
    key, vals = grid.parse_axis("n_shells=2:4:3")
    assert key == "n_shells" and vals.dtype == np.int64 and vals.tolist() == [2, 3, 4]
    with pytest.raises(ValueError, match="n_shells values must be integers"):
        grid.parse_axis("n_shells=1.5,2")


def test_models_disagreeing_on_a_keys_type_is_an_error(registry):
    registry.construction_keys = {"formulation": int}
    with pytest.raises(TypeError, match="formulation"):
        grid.check_key("Z")


def test_a_model_that_fails_to_import_adds_no_keys_and_is_named(monkeypatch):
    real_load = models.load_model

    def load(name):
        if name == "shell":
            raise ImportError("shell is broken")
        return real_load(name)

    monkeypatch.setattr(models, "model_names", lambda: ["fe", "rom", "shell"])
    monkeypatch.setattr(models, "load_model", load)
    monkeypatch.setattr(grid, "UNLOADED", {})
    grid.model_key_types.cache_clear()
    try:
        assert "n_modes" in grid.MODEL_KEYS  # the others still load
        with pytest.raises(ValueError, match=r"n_shells.*failed to import.*shell is broken"):
            grid.check_key("n_shells")
    finally:
        grid.model_key_types.cache_clear()
