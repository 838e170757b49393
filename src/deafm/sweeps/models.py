"""Models by name, through the entry-point group ``deafm.models`` (``rom = deafm_rom:ROM``,
``fe = deafm_fe:BeamFE`` in pyproject.toml), so that the core never imports a model package.

A model class is constructed as ``Model(params, **model_keys)`` with the keys it declares in
``construction_keys`` (name -> type; the ROM's n_modes and formulation, the FE's n_elements and
formulation).
"""

from __future__ import annotations

import functools
from importlib.metadata import entry_points

__all__ = ["GROUP", "model_names", "load_model", "model_keys", "build_model"]

GROUP = "deafm.models"


def _entries() -> dict:
    out = {}
    for ep in sorted(entry_points(group=GROUP), key=lambda e: e.name):
        out.setdefault(ep.name, ep)
    return out


def model_names() -> list:
    return sorted(_entries())


@functools.lru_cache(maxsize=None)
def load_model(name: str):
    """The model class registered as ``name`` (ValueError naming the registered ones)."""
    eps = _entries()
    if name not in eps:
        raise ValueError(f"model must be one of {', '.join(sorted(eps)) or '(none registered)'}, got {name!r}")
    return eps[name].load()


def model_keys(name: str) -> tuple:
    """The construction keys the model declares (``construction_keys``)."""
    return tuple(getattr(load_model(name), "construction_keys", {}))


def check_model_keys(name: str, keys) -> None:
    allowed = model_keys(name)
    bad = [k for k in keys if k not in allowed]
    if bad:
        raise ValueError(f"{bad[0]!r} is not a construction key of model {name!r} "
                         f"({load_model(name).__name__} accepts {', '.join(allowed) or 'none'})")


def build_model(name: str, params, **keys):
    return load_model(name)(params, **keys)
