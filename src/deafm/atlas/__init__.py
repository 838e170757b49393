"""The ROM validity atlas (issue 20): where the one-mode ROM (and n modes) can be trusted,
mapped against the converged FE.

``deafm.atlas(out, only=..., quick=..., tol=0.01, grid=[...], executor=...)`` (this module is
callable: :func:`deafm.atlas.runner.run_atlas`) and ``deafm atlas`` (:mod:`.cli`) run the maps of
:mod:`.maps` on the sweep engine (:mod:`deafm.sweeps`: its tasks, executors and journals) and
write one netCDF file per map, ``summary.json`` and ``index.html`` (:mod:`.report`).
"""

from __future__ import annotations

import sys
import types

from .maps import MAPS
from .runner import DEFAULT_TOL, AtlasResult, run_atlas

__all__ = ["run_atlas", "AtlasResult", "MAPS", "DEFAULT_TOL"]


class _AtlasModule(types.ModuleType):
    """``deafm.atlas(...)`` calls :func:`run_atlas`; ``deafm.atlas.run_atlas`` is the same function."""

    def __call__(self, *args, **kwargs):
        return run_atlas(*args, **kwargs)


sys.modules[__name__].__class__ = _AtlasModule
