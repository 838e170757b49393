"""What a sweep runs over: a grid (outer product of axes) or a list of parameter points.

Keys are the fields of :class:`deafm.params.Params` (SI units, the paper's symbols) and the model
construction keys the registered models declare (``construction_keys``: ``n_elements`` of the FE
mesh, ``n_modes`` of the ROM, ``formulation`` "paper" or "variational"); each key's type is its
field's or the model's. An axis is written ``key=lo:hi:n`` (``n`` equally spaced values,
``numpy.linspace``) or ``key=v1,v2,...``. Every value is validated before anything runs: a bad
key, value or spacing raises ``ValueError`` naming the key, the value and what is allowed.

Points are numbered in C order over the axes as given (the last axis varies fastest); the number
is the point's identity in the journal and in the assembled Dataset.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass

import numpy as np

from ..params import Params
from .. import validate

__all__ = ["MODEL_KEYS", "MAX_POINTS", "Grid", "parse_axis", "parse_value", "make_grid", "check_key"]

#: points of a sweep at most unless raised (``max_points=``, ``--max-points``): beyond it a sweep is
#: refused before anything is parsed further, allocated or run. 10^5 points of the cheapest task
#: (frequencies, ~1 ms each) are minutes; of simulate, hours on a laptop.
MAX_POINTS = 100_000


def check_max_points(max_points) -> int:
    return validate.integer_at_least("max_points (--max-points)", max_points, 1)


def _too_many(n, what, max_points):
    return ValueError(f"{what} has {n:,} points, more than max_points = {max_points:,}: refused before anything "
                      f"runs; use a coarser grid, or raise the limit (--max-points N, max_points=N) if you mean it")

_TYPES = {"float": float, "int": int, "bool": bool, "str": str}
_PARAM_TYPES = {f.name: _TYPES.get(f.type, f.type) if isinstance(f.type, str) else f.type
                for f in dataclasses.fields(Params)}
_PARAM_FIELDS = tuple(_PARAM_TYPES)


#: registered models that failed to import (name -> message): they add no keys; using one raises
UNLOADED: dict = {}


@functools.lru_cache(maxsize=None)
def model_key_types() -> dict:
    """The keys that configure a model rather than the physics (passed to its constructor) and their
    types: the union of the registered models' ``construction_keys`` (:mod:`.models`). A model
    that fails to import adds none (:data:`UNLOADED`; building it raises its own ImportError), so
    that one broken model does not stop the sweeps of the others."""
    from .models import load_model, model_names

    out = {}
    for name in model_names():
        try:
            cls = load_model(name)
        except ImportError as exc:
            UNLOADED[name] = f"{type(exc).__name__}: {exc}"
            continue
        for key, typ in getattr(cls, "construction_keys", {}).items():
            if out.setdefault(key, typ) is not typ:
                raise TypeError(f"models disagree on the type of construction key {key!r}")
    return out


def key_type(key: str):
    """The type of a sweep key (a Params field's or a model's construction key's)."""
    return _PARAM_TYPES[key] if key in _PARAM_TYPES else model_key_types()[key]


def __getattr__(name):  # MODEL_KEYS is read from the models on first use (entry points)
    if name == "MODEL_KEYS":
        return tuple(model_key_types())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def check_key(key: str, what: str = "grid") -> str:
    allowed = _PARAM_FIELDS + tuple(model_key_types())
    if key not in allowed:
        broken = f" (models that failed to import: {UNLOADED})" if UNLOADED else ""
        raise ValueError(f"{what} key {key!r} is not a Params field nor a model key; allowed: "
                         f"{', '.join(sorted(allowed))}{broken}")
    return key


def parse_value(key: str, text: str, what: str = "grid"):
    """One value of ``key`` from text, typed by :func:`key_type`: a str, a bool (true/false), or a
    number (integers checked where the axis is typed)."""
    text = text.strip()
    typ = key_type(key)
    if typ is str:
        return text
    if typ is bool:
        low = text.lower()
        if low not in ("true", "false", "1", "0"):
            raise ValueError(f"{what} {key} must be true or false, got {text!r}")
        return low in ("true", "1")
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{what} {key} must be a number, got {text!r}") from None
    return v


def _typed(key: str, values, what: str):
    """The axis values as a 1-d array of the key's type, checked (finite, integral, in range)."""
    values = list(values)
    if not values:
        raise ValueError(f"{what} {key}: no values given")
    if key_type(key) is str:
        if not all(isinstance(v, str) for v in values):
            raise ValueError(f"{what} {key} values must be strings, got {values!r}")
        arr = np.array(values, dtype=str)
    elif key_type(key) is bool:
        if not all(isinstance(v, (bool, np.bool_)) for v in values):
            raise ValueError(f"{what} {key} values must be True or False, got {values!r}")
        arr = np.array(values, dtype=bool)
    else:
        out = []
        for v in values:
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise ValueError(f"{what} {key} values must be numbers, got {v!r}")
            if not math.isfinite(float(v)):
                raise ValueError(f"{what} {key} values must be finite, got {v!r}")
            out.append(v)
        if key_type(key) is int:
            bad = [v for v in out if float(v) != round(float(v)) or float(v) < 1]
            if bad:
                raise ValueError(f"{what} {key} values must be integers >= 1, got {bad[0]!r}")
            arr = np.array([int(round(float(v))) for v in out], dtype=np.int64)
        else:
            arr = np.array(out, dtype=np.float64)
    if len(set(arr.tolist())) != len(arr):
        raise ValueError(f"{what} {key}: values repeat ({arr.tolist()!r}); each value must appear once")
    return arr


def parse_axis(spec: str, max_points: int = MAX_POINTS):
    """'key=lo:hi:n' or 'key=v1,v2,...' -> (key, typed values)."""
    if not isinstance(spec, str) or "=" not in spec:
        raise ValueError(f"--grid expects key=lo:hi:n or key=v1,v2,..., got {spec!r}")
    key, body = (s.strip() for s in spec.split("=", 1))
    check_key(key)
    return key, axis_values(key, body, max_points=max_points)


def axis_values(key: str, values, what: str = "grid", max_points: int = MAX_POINTS):
    """Values of an axis from a 'lo:hi:n' / 'v1,v2' string or a sequence."""
    if isinstance(values, str):
        body = values.strip()
        if ":" in body:
            parts = body.split(":")
            if len(parts) != 3 or key_type(key) in (str, bool):
                raise ValueError(f"{what} {key}={body!r}: a range is lo:hi:n (numeric keys only)")
            lo, hi = parse_value(key, parts[0], what), parse_value(key, parts[1], what)
            try:
                n = int(parts[2])
            except ValueError:
                raise ValueError(f"{what} {key}={body!r}: n must be an integer >= 1, got {parts[2]!r}") from None
            if n < 1 or (n == 1 and lo != hi):
                raise ValueError(f"{what} {key}={body!r}: n must be >= 2 for lo != hi (>= 1 for lo = hi), got {n}")
            if n > max_points:
                raise _too_many(n, f"{what} axis {key}={body!r}", max_points)
            vals = np.linspace(lo, hi, n)
            if key_type(key) is int:
                if not np.all(vals == np.round(vals)):
                    raise ValueError(f"{what} {key}={body!r}: the range does not give integers ({vals.tolist()!r})")
            vals = vals.tolist()
        else:
            vals = [parse_value(key, v, what) for v in body.split(",") if v.strip() != ""]
    else:
        vals = list(np.atleast_1d(np.asarray(values, dtype=object)).tolist())
    return _typed(key, vals, what)


def _spec_length(spec):
    """The number of values of a 'key=lo:hi:n' or 'key=v1,v2' axis, read without building it
    (None when ``spec`` is not such a string: it is parsed and reported as usual)."""
    if not isinstance(spec, str) or "=" not in spec:
        return None
    body = spec.split("=", 1)[1].strip()
    if ":" in body:
        parts = body.split(":")
        try:
            return int(parts[2]) if len(parts) == 3 and int(parts[2]) >= 1 else None
        except ValueError:
            return None
    return sum(1 for v in body.split(",") if v.strip() != "")


def _check_values(key, arr, base: Params, what):
    if key in _PARAM_FIELDS:
        for v in arr.tolist():
            try:
                base.replace(**{key: v})
            except ValueError as exc:
                raise ValueError(f"{what} {key}={v!r}: {exc}") from None


@dataclass(frozen=True)
class Grid:
    """The points of a sweep. ``axes``: ((key, values), ...) for an outer-product grid, or
    ``points``: a tuple of {key: value} (all with the same keys) for a list of points."""

    axes: tuple = ()
    points: tuple | None = None

    @property
    def is_list(self) -> bool:
        return self.points is not None

    @property
    def keys(self) -> tuple:
        if self.is_list:
            return tuple(self.points[0]) if self.points else ()
        return tuple(k for k, _ in self.axes)

    @property
    def shape(self) -> tuple:
        if self.is_list:
            return (len(self.points),)
        return tuple(len(v) for _, v in self.axes)

    @property
    def dims(self) -> tuple:
        return ("point",) if self.is_list else self.keys

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    def point(self, index: int) -> dict:
        """The assignment {key: value} of point ``index`` (plain Python types)."""
        if self.is_list:
            return dict(self.points[index])
        idx = np.unravel_index(index, self.shape)
        return {k: v[i].item() for (k, v), i in zip(self.axes, idx)}

    def describe(self) -> list:
        """JSON-able description (exact floats: repr round-trips)."""
        if self.is_list:
            return [{"point": i, **p} for i, p in enumerate(self.points)]
        return [{"key": k, "values": v.tolist()} for k, v in self.axes]


def make_grid(grid, base: Params, fixed=(), max_points: int = MAX_POINTS) -> Grid:
    """A :class:`Grid` from a dict {key: values or 'lo:hi:n'}, a list of ('key', values) pairs or
    'key=...' strings (outer product), or a list of dicts (a list of points). ``fixed``: keys set
    elsewhere (``--set``), which may not be swept too. More than ``max_points`` points: refused
    (ValueError with the count) before the values are checked."""
    what = "grid"
    max_points = check_max_points(max_points)
    if isinstance(grid, Grid):
        if grid.size > max_points:
            raise _too_many(grid.size, "the grid", max_points)
        return grid
    if isinstance(grid, dict):
        items = list(grid.items())
    elif isinstance(grid, (list, tuple)) and grid and all(isinstance(g, dict) for g in grid):
        if len(grid) > max_points:
            raise _too_many(len(grid), "the list of points", max_points)
        keys = list(grid[0])
        for k in keys:
            check_key(k, "points")
            if k in fixed:
                raise ValueError(f"points key {k!r} is also set (--set {k}=...); give it in one place")
        pts = []
        for i, g in enumerate(grid):
            if sorted(g) != sorted(keys):
                raise ValueError(f"points: point {i} has keys {sorted(g)}, point 0 has {sorted(keys)}; "
                                 "every point must set the same keys")
            pts.append({k: g[k] for k in keys})
        if not keys:
            raise ValueError("points: each point must set at least one key")
        for k in keys:
            for i, p in enumerate(pts):
                p[k] = _typed(k, [p[k]], f"points[{i}]").tolist()[0]
            _check_values(k, np.array([p[k] for p in pts], dtype=object), base, "points")
        seen = set()
        for i, p in enumerate(pts):
            key = tuple(p[k] for k in keys)
            if key in seen:
                raise ValueError(f"points: point {i} ({p!r}) repeats an earlier point")
            seen.add(key)
        return Grid(points=tuple(pts))
    elif isinstance(grid, (list, tuple)):
        lengths = [_spec_length(g) for g in grid]
        if all(n is not None for n in lengths) and math.prod(lengths) > max_points:
            raise _too_many(math.prod(lengths), f"the grid ({' x '.join(map(str, lengths))})", max_points)
        items = []
        for g in grid:
            if isinstance(g, str):
                items.append(parse_axis(g, max_points))
            elif isinstance(g, (list, tuple)) and len(g) == 2:
                items.append(tuple(g))
            else:
                raise ValueError(f"grid entries must be 'key=...' strings or (key, values) pairs, got {g!r}")
    else:
        raise ValueError(f"grid must be a dict {{key: values}}, a list of axes or a list of point dicts, got {grid!r}")
    if not items:
        raise ValueError("grid: give at least one axis")
    axes, seen = [], set()
    for key, values in items:
        check_key(key, what)
        if key in seen:
            raise ValueError(f"grid key {key!r} is given twice")
        if key in fixed:
            raise ValueError(f"grid key {key!r} is also set (--set {key}=...); give it in one place")
        seen.add(key)
        if isinstance(values, np.ndarray) and values.dtype.kind in "ifUb":
            arr = values
        else:
            arr = axis_values(key, values, what, max_points=max_points)
        if arr.size > max_points:
            raise _too_many(arr.size, f"grid axis {key}", max_points)
        axes.append((key, arr))
    n = math.prod(int(a.size) for _, a in axes)  # exact (Python integers): no overflow
    if n > max_points:
        raise _too_many(n, f"the grid ({' x '.join(str(a.size) for _, a in axes)})", max_points)
    axes = [(key, _typed(key, arr.tolist(), what)) for key, arr in axes]
    for key, arr in axes:
        _check_values(key, arr, base, what)
    return Grid(axes=tuple(axes))
