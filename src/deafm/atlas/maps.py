"""The maps of the atlas: their default grids and how each one is computed from sweeps.

A map is a set of sweeps of the existing tasks (:mod:`deafm.sweeps.tasks`: ``frequencies``,
``equilibrium``, ``critical_voltage``, ``static_curve``) on both models, run by
:class:`deafm.atlas.runner.Context` (one journal per sweep: a killed atlas resumes), and the
assembly of their results into one labelled ``xarray.Dataset``:

* the physical axes (``formulation``, ``phi_frac`` or ``phi_dc``, ``Z``, ``H``, ``ell`` ...) are the
  map's dims, in order, then ``n_modes`` for every ROM quantity;
* ``phi_frac`` is phi_dc / phi_cr, phi_cr the FE critical voltage of the point's formulation (its
  loss of stability: flutter of the paper form, divergence of the variational one); the volts are
  the 2-d coordinate ``phi_dc`` (formulation, phi_frac);
* the FE reference is the finer of two meshes (``meshes``), its own relative error estimated by
  Richardson extrapolation at the cubic-Hermite order 4 (measured 3.99 by ``deafm verify
  --only convergence-h``): ``fe_err_est_q = |q_fine - q_coarse| / ((n_fine / n_coarse)^4 - 1) / |q_fine|``;
  map ``linear`` refines a point's mesh (doubling, up to ``max_elements``) while the estimate does
  not resolve the ROM error it judges, and stops at the FE's round-off floor (``fe_n_elements``,
  ``fe_round_off_floor``);
* ``rel_err_q = rom_q / fe_q - 1`` (signed); the trust region at ``tol`` is ``|rel_err_q| <= tol``;
  ``modes_needed_q`` is the smallest ``n_modes`` of the map that holds ``q`` to ``tol`` (0: none
  of them does; -1: not computed, see the status); ``fe_resolved_q`` says whether the FE's estimate
  is at most a tenth of the error it judges and of ``tol`` (floor 1e-8), i.e. whether the FE is
  fine enough to judge the ROM there;
* a point where a model has no equilibrium (inside the jump to contact) or fails is marked in
  ``fe_status`` / ``rom_status`` ("ok", "no_equilibrium", "complex_frequency", "no_fold" (static:
  no jump to contact in the traced range), "failed") with the
  model's message in ``fe_message`` / ``rom_message``; its values are NaN, never dropped or filled.
"""

from __future__ import annotations

import hashlib
import itertools
from dataclasses import dataclass, field

import numpy as np

__all__ = ["MapDef", "MAPS", "RICHARDSON_ORDER", "FE_FLOOR", "resolve_axes", "ATLAS_KEYS"]

#: the FE's observed h-order (cubic Hermite; ``deafm verify --only convergence-h``: 3.99)
RICHARDSON_ORDER = 4.0
#: the smallest error an FE estimate is asked to resolve (issue 20: a floor of 1e-8)
FE_FLOOR = 1e-8
#: atlas-only axis keys (not Params fields): the DC voltage as a fraction of phi_cr
ATLAS_KEYS = ("phi_frac",)

_UNITS = {"phi_frac": "1", "phi_dc": "V", "Z": "m", "H": "J", "ell": "m", "L": "m", "b": "m", "d": "m",
          "R": "m", "mu": "Pa", "eps": "F/m", "rho": "kg/m^3", "c": "1", "phi_ac": "V", "Omega": "1"}
_LONG = {"phi_frac": "DC voltage / critical voltage of the formulation (FE)", "phi_dc": "DC voltage",
         "Z": "tip-sample separation", "H": "Hamaker constant", "ell": "material length scale",
         "formulation": "weak form: paper (Eq. 19-20 as printed) or variational", "n_modes": "ROM modes"}


@dataclass(frozen=True)
class MapDef:
    """A map: its name, title, default and quick axes (functions of the base Params: the values
    may depend on it), ROM modes, FE meshes and the function that computes it."""

    name: str
    title: str
    axes: object  # callable(base, quick) -> [(key, values)], values None = computed by the map
    build: object  # callable(ctx, spec) -> xarray.Dataset
    quantities: tuple  # (q, long name, units) compared ROM vs FE
    n_modes: tuple = (1, 2, 4)
    meshes: tuple = (16, 32)
    quick_meshes: tuple = (8, 16)
    plot_axes: tuple = ()  # (y key, x key) of the report's maps, by preference
    x_log: bool = True
    refine: bool = False  # the builder refines the FE mesh per point (MapSpec.max_elements)


@dataclass
class MapSpec:
    """A map resolved for one run: axes (key, values or None), modes, meshes, tol, base."""

    mdef: MapDef
    axes: list
    n_modes: tuple
    meshes: tuple
    tol: float
    base: object
    quick: bool
    max_elements: int = 0  # the finest FE mesh of the refinement (0: the finer of meshes, no refinement)
    extra: dict = field(default_factory=dict)


# -- grid resolution ---------------------------------------------------------------------------------

def _fraction_axis(body: str):
    """The values of ``phi_frac=lo:hi:n`` or ``phi_frac=v1,v2`` (the sweep's grid syntax), each in [0, 1)."""
    try:
        if ":" in body:
            lo, hi, n = body.split(":")
            if int(n) < 1 or (int(n) == 1 and float(lo) != float(hi)):
                raise ValueError
            values = np.linspace(float(lo), float(hi), int(n))
        else:
            values = np.array([float(v) for v in body.split(",") if v.strip()])
    except ValueError:
        raise ValueError(f"--grid phi_frac={body!r}: expected lo:hi:n or v1,v2,... (numbers; n >= 2)") from None
    if values.size == 0 or not all(0.0 <= v < 1.0 for v in values.tolist()):
        raise ValueError(f"--grid phi_frac={body!r}: the fraction of the critical voltage must be in [0, 1), "
                         f"got {values.tolist()!r}")
    if len(set(values.tolist())) != values.size:
        raise ValueError(f"--grid phi_frac={body!r}: values repeat; each value must appear once")
    return values


def _parse_override(spec: str, max_points: int):
    """``key=lo:hi:n`` or ``key=v1,v2`` (the sweep's grid syntax) -> (key, values)."""
    from ..sweeps.grid import axis_values, check_key

    if not isinstance(spec, str) or "=" not in spec:
        raise ValueError(f"--grid expects key=lo:hi:n or key=v1,v2,... (the sweep's grid syntax), got {spec!r}")
    key, body = (s.strip() for s in spec.split("=", 1))
    if key == "n_elements":
        raise ValueError("--grid n_elements: the FE meshes are the atlas's reference, not an axis; "
                         "give them with --meshes N_COARSE,N_FINE")
    if key == "phi_frac":
        return key, _fraction_axis(body)
    try:
        check_key(key, "--grid")
    except ValueError as exc:
        raise ValueError(f"{exc}; and the atlas's phi_frac (phi_dc / phi_cr)") from None
    values = axis_values(key, body, "--grid", max_points=max_points)
    if key == "formulation":
        bad = [v for v in values.tolist() if v not in ("paper", "variational")]
        if bad:
            raise ValueError(f"--grid formulation: must be paper or variational, got {bad[0]!r}")
    return key, values


def _check_params_values(key, values, base) -> None:
    """Each value of a Params field through Params' own checks (ValueError naming the key)."""
    import dataclasses

    if key not in {f.name for f in dataclasses.fields(base)}:
        return
    for v in values.tolist():
        try:
            base.replace(**{key: v})
        except ValueError as exc:
            raise ValueError(f"--grid {key}={v!r}: {exc}") from None


def resolve_axes(mdef: MapDef, base, quick: bool, overrides=(), max_points: int = 100_000):
    """The map's axes after ``overrides`` (``--grid`` specs): an axis of the same key is replaced,
    ``phi_dc`` replaces ``phi_frac`` (and the reverse), ``n_modes`` replaces the ROM modes, any
    other key is added as a new axis (before the last one). Returns (axes, n_modes)."""
    axes = list(mdef.axes(base, quick))
    n_modes = mdef.n_modes
    for spec in overrides:
        key, values = _parse_override(spec, max_points)
        _check_params_values(key, values, base)
        if key == "n_modes":
            n_modes = tuple(int(v) for v in values.tolist())
            continue
        keys = [k for k, _ in axes]
        twin = {"phi_dc": "phi_frac", "phi_frac": "phi_dc"}.get(key)
        if key in keys:
            axes[keys.index(key)] = (key, values)
        elif twin in keys:
            axes[keys.index(twin)] = (key, values)
        else:
            axes.insert(max(len(axes) - 1, 1), (key, values))
    if not any(k == "formulation" for k, _ in axes):
        raise ValueError("a map needs a formulation axis")
    return axes, n_modes


# -- helpers -------------------------------------------------------------------------------------

def _status_of(message: str) -> str:
    return "no_equilibrium" if "no equilibrium" in message else "failed"


def _richardson(coarse, fine, n_coarse, n_fine):
    """Relative error estimate of ``fine`` (Richardson at :data:`RICHARDSON_ORDER`)."""
    r = np.asarray(n_fine, dtype=float) / np.asarray(n_coarse, dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.abs(fine - coarse) / (r ** RICHARDSON_ORDER - 1.0) / np.abs(fine)


def _coord(key, values):
    attrs = {"units": _UNITS[key]} if key in _UNITS else {}
    if key in _LONG:
        attrs["long_name"] = _LONG[key]
    arr = np.asarray(values)
    return ((key,), arr.astype(str) if arr.dtype.kind == "U" else arr, attrs)


#: keys that enter only the tip-sample force: phi_cr is computed at their base values (the beam's
#: loss of stability under the voltage, measured at the base Z and H)
TIP_KEYS = ("phi_frac", "phi_dc", "Z", "H", "R", "a0", "E_star", "gamma", "eta_v", "force_law")


def cv_keys(spec) -> tuple:
    """The axes phi_cr depends on: formulation and every axis but the tip-sample ones."""
    return tuple(k for k, _ in spec.axes if k not in TIP_KEYS)


def critical_voltages(ctx, spec):
    """phi_cr (V) at every combination of the :func:`cv_keys` axes: the FE critical voltage on the
    finer mesh (task critical_voltage), {(values of cv_keys): phi_cr}."""
    keys = cv_keys(spec)
    combos = list(itertools.product(*[np.asarray(dict(spec.axes)[k]).tolist() for k in keys]))
    pts = [dict(zip(keys, c)) for c in combos]
    ds = ctx.sweep("critical_voltage", "critical_voltage", pts, "fe", spec.base,
                   model_options={"n_elements": spec.meshes[-1]})
    out = {}
    for i, c in enumerate(combos):
        if str(ds.status.values[i]) != "ok":
            raise RuntimeError(f"the FE critical voltage at {pts[i]} failed: {ds.message.values[i]}")
        out[c] = float(ds.phi_cr.values[i])
    return out


def jump_in_separation(ctx, spec):
    """Z* at phi_dc = 0 (m): the fold of the FE static curve on the finer mesh (task static_curve)."""
    base = spec.base
    ds = ctx.sweep("jump_in", "static_curve", [{"phi_dc": 0.0}], "fe", base,
                   model_options={"n_elements": spec.meshes[-1], "formulation": "paper"},
                   options={"Z_min": base.Z / 100.0, "Z_max": base.Z})
    if str(ds.status.values[0]) != "ok" or int(ds.n_folds.values[0]) < 1:
        raise RuntimeError(f"the FE static curve at phi_dc = 0 found no jump to contact between {base.Z / 100:.3g} "
                           f"and {base.Z:.3g} m ({ds.message.values[0] or 'no fold'}); give --grid Z=...")
    return float(ds.fold_Z.values[0])


@dataclass
class Points:
    """The physical points of a map: C-order product of its axes, each as a sweep assignment."""

    keys: tuple
    shape: tuple
    assignments: list  # sweep assignments (phi_frac turned into phi_dc)
    coords: dict


def physical_points(spec, phi_cr=None) -> Points:
    keys = tuple(k for k, _ in spec.axes)
    vals = [v for _, v in spec.axes]
    coords = {k: _coord(k, v) for k, v in spec.axes}
    ck = cv_keys(spec)
    assigns = []
    for combo in itertools.product(*[np.asarray(v).tolist() for v in vals]):
        a = dict(zip(keys, combo))
        if "phi_frac" in a:
            a["phi_dc"] = float(a.pop("phi_frac")) * phi_cr[tuple(a[k] for k in ck)]
        assigns.append(a)
    if "phi_frac" in keys:
        shape = tuple(len(dict(spec.axes)[k]) for k in ck)
        combos = list(itertools.product(*[np.asarray(dict(spec.axes)[k]).tolist() for k in ck]))
        cr = np.array([phi_cr[c] for c in combos]).reshape(shape)
        fr = np.asarray(dict(spec.axes)["phi_frac"], dtype=float)
        coords["phi_dc"] = (ck + ("phi_frac",), cr[..., None] * fr, {"units": "V", "long_name": "DC voltage"})
        coords["phi_cr"] = (ck, cr, {"units": "V", "long_name": "critical DC voltage (FE, finer mesh, base Z "
                                                               "and H)"})
    return Points(keys, tuple(len(v) for v in vals), assigns, coords)


# -- the linear map -------------------------------------------------------------------------------

def _linear_axes(base, quick):
    nphi, nz = (3, 3) if quick else (9, 9)
    return [("formulation", np.array(["paper", "variational"])),
            ("phi_frac", np.linspace(0.0, 0.95, nphi)),
            ("Z", None)]  # None: from 1.05 Z*(phi_dc = 0) to 10 Z, log-spaced (computed)


def _default_Z(ctx, spec, n):
    zstar = jump_in_separation(ctx, spec)
    spec.extra["jump_in_Z_phi0"] = zstar
    return np.geomspace(1.05 * zstar, 10.0 * spec.base.Z, n)


def _resolve_computed(ctx, spec):
    """Axes whose values the map computes (None) filled in; phi_cr when phi_frac is an axis."""
    axes = []
    for k, v in spec.axes:
        if v is None and k == "Z":
            v = _default_Z(ctx, spec, 3 if spec.quick else 9)
        axes.append((k, np.asarray(v)))
    spec.axes = axes
    phi_cr = None
    if "phi_frac" in dict(axes):
        phi_cr = critical_voltages(ctx, spec)
        spec.extra["phi_cr"] = {"/".join(map(str, k)): v for k, v in phi_cr.items()}
    return physical_points(spec, phi_cr)


def _model_sweeps(ctx, spec, pts, stage, task, options_of):
    """Run ``task`` on the FE at both meshes and on the ROM at every n_modes; returns
    ({n_el: (ds, index of each point)}, {n_modes: ...}). ``options_of(model, n)`` -> task options."""
    fe, rom = {}, {}
    for model, ns, key, out in (("fe", spec.meshes, "n_elements", fe), ("rom", spec.n_modes, "n_modes", rom)):
        # one sweep per distinct option set (frequencies: k = min(2, n_modes))
        groups = {}
        for n in ns:
            groups.setdefault(tuple(sorted(options_of(model, n).items())), []).append(n)
        for opts, group in groups.items():
            plist = [dict(a, **{key: n}) for n in group for a in pts.assignments]
            suffix = "" if len(groups) == 1 else "_" + "_".join(f"{k}{v}" for k, v in opts)
            ds = ctx.sweep(f"{stage}_{model}{suffix}", task, plist, model, spec.base, options=dict(opts))
            for j, n in enumerate(group):
                out[n] = (ds, j * len(pts.assignments))
    return fe, rom


def _take(ds, offset, size, name):
    return np.asarray(ds[name].values[offset:offset + size])


def _merge_status(sources, npt):
    """(status, message) object arrays over the points: the first sweep of ``sources`` [(ds,
    offset)] that did not succeed at a point gives its status ("no_equilibrium" when the model
    says so, else "failed") and its message."""
    status = np.full(npt, "ok", dtype=object)
    message = np.full(npt, "", dtype=object)
    for ds, off in sources:
        st, msg = _take(ds, off, npt, "status"), _take(ds, off, npt, "message")
        for i in range(npt):
            if status[i] == "ok" and str(st[i]) != "ok":
                status[i] = _status_of(str(msg[i])) if str(st[i]) == "failed" else str(st[i])
                message[i] = str(msg[i])
    return status, message


def build_linear(ctx, spec):
    """Map ``linear``: omega1, omega2 (nondimensional, Eq. 18) and the static tip (m), ROM at
    each n_modes against the FE (two meshes, Richardson estimate)."""
    import xarray as xr

    pts = _resolve_computed(ctx, spec)
    npt, shape = len(pts.assignments), pts.shape
    freq_fe, freq_rom = _model_sweeps(ctx, spec, pts, "frequencies", "frequencies",
                                      lambda model, n: {"k": 2 if model == "fe" else min(2, n)})
    eq_fe, eq_rom = _model_sweeps(ctx, spec, pts, "equilibrium", "equilibrium", lambda model, n: {})

    def model_values(freq_entry, eq_entry, npt):
        """(omega (npt, 2), tip (npt,), status (npt,), message (npt,)) of one sweep block."""
        dsf, of = freq_entry
        dse, oe = eq_entry
        om = np.full((npt, 2), np.nan)
        k = dsf.omega_re.shape[1]
        re = _take(dsf, of, npt, "omega_re")
        im = _take(dsf, of, npt, "omega_im")
        tip = _take(dse, oe, npt, "tip").astype(float)
        status, message = _merge_status(((dse, oe), (dsf, of)), npt)
        for i in range(npt):
            if status[i] == "ok" and np.any(im[i] != 0.0):
                status[i] = "complex_frequency"
                message[i] = (f"linearised frequencies {(re[i] + 1j * im[i]).tolist()!r}: not a real spectrum "
                              "(flutter or divergence)")
        om[:, :k] = re
        bad = status != "ok"
        om[bad] = np.nan
        tip[bad] = np.nan
        return om, tip, status, message

    nc, nf = spec.meshes
    c_om, c_tip, c_st, c_msg = model_values(freq_fe[nc], eq_fe[nc], npt)
    f_om, f_tip, f_st, f_msg = model_values(freq_fe[nf], eq_fe[nf], npt)
    fe_status = np.where(f_st != "ok", f_st, c_st).astype(object)
    fe_message = np.where(f_st != "ok", f_msg, c_msg).astype(object)
    fe_bad = fe_status != "ok"
    f_om[fe_bad] = np.nan
    f_tip[fe_bad] = np.nan
    to_hz = np.array([spec.base.replace(**{k: v for k, v in a.items() if k != "formulation"}).to_hz(1.0)
                      for a in pts.assignments])

    nm = len(spec.n_modes)
    r_om = np.full((npt, nm, 2), np.nan)
    r_tip = np.full((npt, nm), np.nan)
    r_st = np.full((npt, nm), "ok", dtype=object)
    r_msg = np.full((npt, nm), "", dtype=object)
    for j, n in enumerate(spec.n_modes):
        om, tip, st, msg = model_values(freq_rom[n], eq_rom[n], npt)
        if n < 2:
            om[:, 1] = np.nan
        r_om[:, j], r_tip[:, j], r_st[:, j], r_msg[:, j] = om, tip, st, msg

    # refinement: a point whose FE estimate does not resolve the ROM error it judges (and tol)
    # gets the next mesh (twice the finer), up to max_elements; the estimate is then that of the
    # point's two finest meshes
    n_c, n_f = np.full(npt, nc), np.full(npt, nf)
    floor_hit = np.zeros(npt, dtype=bool)
    n = nf
    while True:
        with np.errstate(invalid="ignore", divide="ignore"):
            rel_om = r_om / f_om[:, None, :] - 1.0
            rel_tip = r_tip / f_tip[:, None] - 1.0
        est_om = _richardson(c_om, f_om, n_c[:, None], n_f[:, None])
        est_tip = _richardson(c_tip, f_tip, n_c, n_f)
        if 2 * n > spec.max_elements:
            break
        driving = np.column_stack([_unresolved(rel_om[..., 0], est_om[:, 0], spec.tol),
                                   _unresolved(rel_om[..., 1], est_om[:, 1], spec.tol),
                                   _unresolved(rel_tip, est_tip, spec.tol)])
        need = (n_f == n) & (fe_status == "ok") & ~floor_hit & driving.any(axis=1)
        idx = np.flatnonzero(need)
        if idx.size == 0:
            break
        sub = [dict(pts.assignments[i], n_elements=2 * n) for i in idx]
        # the points refined depend on tol: their sweeps are named by them (a rerun resumes them,
        # another tol that refines other points has sweeps of its own)
        tag = hashlib.sha256(idx.astype(np.int64).tobytes()).hexdigest()[:8]
        dsf = ctx.sweep(f"frequencies_fe_n{2 * n}_{tag}", "frequencies", sub, "fe", spec.base, options={"k": 2})
        dse = ctx.sweep(f"equilibrium_fe_n{2 * n}_{tag}", "equilibrium", sub, "fe", spec.base)
        om, tip, st, msg = model_values((dsf, 0), (dse, 0), idx.size)
        # past the round-off floor a finer mesh is worse (FE omega1 against the exact beam at 0 V:
        # 9.2e-9 at 32 elements, 1.5e-7 at 64, 1.3e-6 at 128) and Richardson under-estimates its
        # error: a point whose difference did not shrink by 2^2 at least (observed order < 2, the
        # theory's being 4) in a quantity it was refined for keeps its meshes and is refined no further
        with np.errstate(invalid="ignore", divide="ignore"):
            d_old = np.abs(np.column_stack([f_om[idx] - c_om[idx], f_tip[idx] - c_tip[idx]]))
            d_new = np.abs(np.column_stack([om - f_om[idx], tip - f_tip[idx]]))
            # counted: the quantities refined for, and any other whose last difference was above
            # round-off (1e-10 relative; the exact static tip at 0 V differs by ~1e-12)
            ref = np.abs(np.column_stack([f_om[idx], f_tip[idx]]))
            counted = driving[idx] | (d_old > 1e-10 * ref)
            floor = np.any((d_new > 0.25 * d_old) & counted, axis=1) & (st == "ok")
        floor_hit[idx[floor]] = True
        keep = ~floor
        idx, om, tip, st, msg = idx[keep], om[keep], tip[keep], st[keep], msg[keep]
        c_om[idx], c_tip[idx] = f_om[idx], f_tip[idx]
        f_om[idx], f_tip[idx] = om, tip
        fe_status[idx] = np.where(st != "ok", st, fe_status[idx])
        fe_message[idx] = np.where(st != "ok", msg, fe_message[idx])
        n_c[idx], n_f[idx] = n, 2 * n
        n *= 2

    dims = pts.keys
    mdims = dims + ("n_modes",)
    rs = lambda a: a.reshape(shape + a.shape[1:])  # noqa: E731
    nd = {"units": "1"}
    V = {}
    for q, idx in (("omega1", 0), ("omega2", 1)):
        label = f"{'first' if idx == 0 else 'second'} linearised circular frequency about the equilibrium"
        V[f"fe_{q}"] = (dims, rs(f_om[:, idx]), dict(nd, long_name=f"FE {label} (nondimensional, Eq. 18), "
                                                               "fe_n_elements"))
        V[f"fe_f{idx + 1}_Hz"] = (dims, rs(f_om[:, idx] * to_hz), {"units": "Hz", "long_name": f"FE {label} / 2 pi"})
        V[f"fe_err_est_{q}"] = (dims, rs(est_om[:, idx]), dict(nd, long_name=f"FE relative error estimate of fe_{q} "
                                                                            "(Richardson, fe_n_elements and half, order 4)"))
        V[f"rom_{q}"] = (mdims, rs(r_om[:, :, idx]), dict(nd, long_name=f"ROM {label} (nondimensional, Eq. 18)"
                                                          + ("; NaN at n_modes = 1 (one mode has one frequency)"
                                                             if idx == 1 else "")))
        V[f"rel_err_{q}"] = (mdims, rs(rel_om[:, :, idx]), dict(nd, long_name=f"rom_{q} / fe_{q} - 1"))
    V["fe_tip_m"] = (dims, rs(f_tip), {"units": "m", "long_name": "FE static tip deflection w(L), fe_n_elements"})
    V["fe_n_elements"] = (dims, rs(n_f.astype(np.int64)), {"long_name": "elements of the FE reference at the point "
                                                                         "(refined until it resolves the ROM error)"})
    V["fe_round_off_floor"] = (dims, rs(floor_hit), {"long_name": "a finer mesh did not converge at order >= 2: "
                                                                  "the FE reached its round-off floor here"})
    V["fe_err_est_tip"] = (dims, rs(est_tip), dict(nd, long_name="FE relative error estimate of fe_tip_m "
                                                                 "(Richardson, fe_n_elements and half, order 4)"))
    V["rom_tip_m"] = (mdims, rs(r_tip), {"units": "m", "long_name": "ROM static tip deflection w(L)"})
    V["rel_err_tip"] = (mdims, rs(rel_tip), dict(nd, long_name="rom_tip_m / fe_tip_m - 1"))
    V["fe_status"] = (dims, rs(fe_status.astype(str)), {"long_name": "FE point status: ok, no_equilibrium, "
                                                                     "complex_frequency or failed"})
    V["fe_message"] = (dims, rs(fe_message.astype(str)), {"long_name": "FE failure message (empty when ok)"})
    V["rom_status"] = (mdims, rs(r_st.astype(str)), {"long_name": "ROM point status: ok, no_equilibrium, "
                                                                  "complex_frequency or failed"})
    V["rom_message"] = (mdims, rs(r_msg.astype(str)), {"long_name": "ROM failure message (empty when ok)"})
    V["rom_has_omega2"] = (("n_modes",), np.array([n >= 2 for n in spec.n_modes]),
                           {"long_name": "the ROM has a second frequency (n_modes >= 2)"})
    coords = dict(pts.coords)
    coords["n_modes"] = _coord("n_modes", np.array(spec.n_modes, dtype=np.int64))
    ds = xr.Dataset(V, coords=coords)
    for q, est_name in (("omega1", "fe_err_est_omega1"), ("omega2", "fe_err_est_omega2"), ("tip", "fe_err_est_tip")):
        add_trust(ds, q, est_name, spec.tol)
    return ds


def _judge(err, tol):
    """The largest FE estimate that judges a ROM error ``err``: a tenth of it and of tol, at least
    :data:`FE_FLOOR` (issue 20)."""
    with np.errstate(invalid="ignore"):
        return np.maximum(FE_FLOOR, 0.1 * np.minimum(err, tol))


def _unresolved(rel, est, tol):
    """Points (rows) where the FE estimate ``est`` exceeds the judge of any finite ROM error."""
    err = np.abs(rel)
    with np.errstate(invalid="ignore"):
        bad = np.isfinite(err) & (est[:, None] > _judge(err, tol))
    return bad.any(axis=1)


def add_trust(ds, q, est_name, tol):
    """``modes_needed_q`` and ``fe_resolved_q`` from ``rel_err_q`` (module docstring)."""
    rel = ds[f"rel_err_{q}"]
    err = np.abs(rel.values)
    modes = ds["n_modes"].values
    ok = err <= tol  # NaN compares False
    computed = np.isfinite(err)
    need = np.zeros(err.shape[:-1], dtype=np.int64)
    for j in range(len(modes) - 1, -1, -1):
        need = np.where(ok[..., j], modes[j], need)
    need = np.where(computed.any(axis=-1), need, -1)
    dims = rel.dims[:-1]
    ds[f"modes_needed_{q}"] = (dims, need, {"long_name": f"smallest n_modes with |rel_err_{q}| <= tol "
                                                        "(0: none of the map's n_modes; -1: not computed)",
                                            "tol": float(tol)})
    est = ds[est_name].values[..., None]
    with np.errstate(invalid="ignore"):
        resolved = est <= _judge(err, tol)
    ds[f"fe_resolved_{q}"] = (rel.dims, resolved, {"long_name": f"{est_name} <= max(1e-8, 0.1 min(|rel_err_{q}|, "
                                                                "tol)): the FE is fine enough to judge the ROM here",
                                                   "tol": float(tol)})


# -- the static map -------------------------------------------------------------------------------

def _static_axes(base, quick):
    if quick:
        return [("formulation", np.array(["paper", "variational"])), ("phi_frac", np.array([0.0, 0.9])),
                ("H", base.H * np.array([1.0, 4.0])), ("ell", np.array([base.ell]))]
    return [("formulation", np.array(["paper", "variational"])), ("phi_frac", np.linspace(0.0, 0.95, 5)),
            ("H", base.H * np.array([0.25, 0.5, 1.0, 2.0, 4.0])),
            ("ell", np.array([0.0, base.ell, 2.5 * base.ell]))]


#: the static curve's range, as fractions of the base Z: from Z / 300 (0.2 nm at the paper's 60 nm)
#: up to Z / 2 (30 nm), which holds the jump to contact of every default point (Z* 2-6 nm)
STATIC_Z_RANGE = (1.0 / 300.0, 0.5)


def build_static(ctx, spec):
    """Map ``static``: the static tip deflection at the base Z (m) and the jump to contact (the
    first fold of the static curve, Section 7, Fig. 12): its separation Z* and gap Delta* (m),
    ROM at each n_modes against the FE (two meshes, Richardson estimate)."""
    import xarray as xr

    pts = _resolve_computed(ctx, spec)
    npt, shape = len(pts.assignments), pts.shape
    z_min, z_max = (f * spec.base.Z for f in STATIC_Z_RANGE)
    spec.extra.update(static_Z_min=z_min, static_Z_max=z_max)
    eq_fe, eq_rom = _model_sweeps(ctx, spec, pts, "equilibrium", "equilibrium", lambda model, n: {})
    sc_fe, sc_rom = _model_sweeps(ctx, spec, pts, "static_curve", "static_curve",
                                  lambda model, n: {"Z_min": z_min, "Z_max": z_max})

    def model_values(n, eq, sc):
        dse, oe = eq[n]
        dss, os_ = sc[n]
        vals = np.stack([_take(dse, oe, npt, "tip"), _take(dss, os_, npt, "fold_Z"),
                         _take(dss, os_, npt, "fold_delta")], axis=1).astype(float)
        status, message = _merge_status(((dse, oe), (dss, os_)), npt)
        nf = _take(dss, os_, npt, "n_folds")
        for i in range(npt):
            if status[i] == "ok" and nf[i] < 1:
                status[i] = "no_fold"
                message[i] = f"no jump to contact on the static curve between Z = {z_min:.4g} and {z_max:.4g} m"
        vals[status != "ok"] = np.nan
        return vals, status.astype(str), message.astype(str)

    nc, nf = spec.meshes
    c_v, c_st, c_msg = model_values(nc, eq_fe, sc_fe)
    f_v, f_st, f_msg = model_values(nf, eq_fe, sc_fe)
    fe_status = np.where(f_st != "ok", f_st, c_st)
    fe_message = np.where(f_st != "ok", f_msg, c_msg)
    f_v[fe_status != "ok"] = np.nan
    est = _richardson(c_v, f_v, nc, nf)
    nm = len(spec.n_modes)
    r_v = np.full((npt, nm, 3), np.nan)
    r_st = np.full((npt, nm), "ok", dtype=object)
    r_msg = np.full((npt, nm), "", dtype=object)
    for j, n in enumerate(spec.n_modes):
        r_v[:, j], r_st[:, j], r_msg[:, j] = model_values(n, eq_rom, sc_rom)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = r_v / f_v[:, None, :] - 1.0
    dims = pts.keys
    mdims = dims + ("n_modes",)
    rs = lambda a: a.reshape(shape + a.shape[1:])  # noqa: E731
    V = {}
    for j, (q, label) in enumerate((("tip", f"static tip deflection w(L) at Z = {spec.base.Z:.4g} m"),
                                    ("jump_in_Z", "separation Z* of the jump to contact (first fold)"),
                                    ("jump_in_gap", "gap Delta* at the jump to contact (first fold)"))):
        V[f"fe_{q}_m"] = (dims, rs(f_v[:, j]), {"units": "m", "long_name": f"FE {label}, {nf} elements"})
        V[f"fe_err_est_{q}"] = (dims, rs(est[:, j]), {"units": "1", "long_name": f"FE relative error estimate of "
                                                      f"fe_{q}_m (Richardson, {nc}/{nf} elements, order 4)"})
        V[f"rom_{q}_m"] = (mdims, rs(r_v[:, :, j]), {"units": "m", "long_name": f"ROM {label}"})
        V[f"rel_err_{q}"] = (mdims, rs(rel[:, :, j]), {"units": "1", "long_name": f"rom_{q}_m / fe_{q}_m - 1"})
    st_doc = "ok, no_equilibrium, no_fold or failed"
    V["fe_status"] = (dims, rs(fe_status.astype(str)), {"long_name": f"FE point status: {st_doc}"})
    V["fe_message"] = (dims, rs(fe_message.astype(str)), {"long_name": "FE failure message (empty when ok)"})
    V["rom_status"] = (mdims, rs(r_st.astype(str)), {"long_name": f"ROM point status: {st_doc}"})
    V["rom_message"] = (mdims, rs(r_msg.astype(str)), {"long_name": "ROM failure message (empty when ok)"})
    coords = dict(pts.coords)
    coords["n_modes"] = _coord("n_modes", np.array(spec.n_modes, dtype=np.int64))
    ds = xr.Dataset(V, coords=coords)
    for q in ("tip", "jump_in_Z", "jump_in_gap"):
        add_trust(ds, q, f"fe_err_est_{q}", spec.tol)
    return ds


MAPS = {
    "linear": MapDef("linear", "Linear frequencies and static tip: ROM(n_modes) against the FE",
                     _linear_axes, build_linear,
                     (("omega1", "first frequency", "1"), ("omega2", "second frequency", "1"),
                      ("tip", "static tip deflection", "m")),
                     plot_axes=("phi_frac", "Z"), refine=True),
    "static": MapDef("static", "Static tip and jump to contact (Fig. 12): ROM(n_modes) against the FE",
                     _static_axes, build_static,
                     (("tip", "static tip deflection", "m"), ("jump_in_Z", "jump-in separation Z*", "m"),
                      ("jump_in_gap", "jump-in gap", "m")),
                     plot_axes=("phi_frac", "H"), x_log=True),
}


def check_map_names(only) -> list:
    if only is None:
        return list(MAPS)
    names = [only] if isinstance(only, str) else list(only)
    flat = [n.strip() for item in names for n in str(item).split(",") if n.strip()]
    bad = [n for n in flat if n not in MAPS]
    if bad or not flat:
        raise ValueError(f"--only must name maps among {', '.join(MAPS)}, got {bad[0] if bad else only!r}")
    return list(dict.fromkeys(flat))
