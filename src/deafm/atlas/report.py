"""The atlas report: ``index.html`` with one figure per map and quantity, PNGs beside it (offline).

Each figure has one row per formulation and one column per ROM ``n_modes``: the error field
log10 |rel_err| as a filled contour, the trust contour at ``tol`` (solid) and the 5 % contour
(dashed), the paper's operating point (a star), and a last column with the modes needed for
``tol``. Axes in SI units (phi_dc in V, Z in nm); cells where a model has no value (no equilibrium,
a failure: see ``fe_status`` / ``rom_status``) are left blank and counted under the figure.
"""

from __future__ import annotations

import html
import io as _io

import numpy as np

__all__ = ["write_report", "map_figure"]

_SCALE = {"Z": (1e9, "Z (nm)"), "phi_dc": (1.0, "phi_dc (V)"), "H": (1e19, "H (1e-19 J)"),
          "ell": (1e9, "ell (nm)")}


def _plot_dims(ds, mdef):
    dims = [d for d in ds["fe_status"].dims if d != "formulation"]
    pref = [d for d in mdef.plot_axes if d in dims]
    rest = [d for d in dims if d not in pref]
    order = pref + rest
    if len(order) >= 2:
        return order[0], order[1], [d for d in order[2:]]
    return None, (order[0] if order else None), []


def _extra_selection(ds, extra) -> dict:
    """The index of each extra dim nearest the base parameters (the paper's point), else 0."""
    import json

    base = json.loads(ds.attrs.get("params", "{}"))
    sel = {}
    for d in extra:
        v = ds[d].values
        sel[d] = int(np.argmin(np.abs(v - base[d]))) if d in base and v.dtype.kind == "f" else 0
    return sel


def _axis_values(ds, dim, form, sel=None):
    """Values of ``dim`` for plotting: phi_frac shown as volts of the formulation."""
    if dim == "phi_frac":
        v = ds["phi_dc"].sel(formulation=form)
        return v.isel({d: i for d, i in (sel or {}).items() if d in v.dims}).values, "phi_dc (V)"
    s, label = _SCALE.get(dim, (1.0, dim))
    return ds[dim].values * s, label


def map_figure(ds, mdef, q, tol, contour_5pc=0.05):
    """The figure of quantity ``q`` of map ``ds`` (module docstring); returns (fig, caption)."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib import colors

    ydim, xdim, extra = _plot_dims(ds, mdef)
    forms = ds["formulation"].values.tolist()
    modes = ds["n_modes"].values.tolist()
    rel = ds[f"rel_err_{q}"]
    need = ds[f"modes_needed_{q}"]
    sel = _extra_selection(ds, extra)
    import json

    base = json.loads(ds.attrs.get("params", "{}"))
    fig, axes = plt.subplots(len(forms), len(modes) + 1, figsize=(2.9 * (len(modes) + 1), 2.6 * len(forms)),
                             squeeze=False)
    fig.subplots_adjust(left=0.06, right=0.95, bottom=0.1, top=0.93, wspace=0.35, hspace=0.45)
    levels = np.arange(-8, 1.01, 0.5)
    blank = 0
    for r, form in enumerate(forms):
        xv, xlabel = _axis_values(ds, xdim, form, sel)
        yv, ylabel = _axis_values(ds, ydim, form, sel) if ydim else (None, "")
        for c, n in enumerate(modes + ["need"]):
            ax = axes[r, c]
            if n == "need":
                z = need.sel(formulation=form).isel(**sel)
                title = f"{form}: n_modes needed for {tol:g}"
            else:
                z = np.abs(rel.sel(formulation=form, n_modes=n).isel(**sel))
                title = f"{form}: {n} mode{'s' if n > 1 else ''}"
            if ydim is not None:
                z = z.transpose(ydim, xdim).values.astype(float)
            else:
                z = z.values.astype(float)
            if n != "need":
                blank += int(np.isnan(z).sum())
            ax.set_title(title, fontsize=8)
            if ydim is None:  # one axis: lines
                if n == "need":
                    ax.plot(xv, z, "o-")
                else:
                    ax.semilogy(xv, z, "o-")
                    ax.axhline(tol, color="k")
                    ax.axhline(contour_5pc, color="k", ls="--")
                ax.set_xlabel(xlabel, fontsize=8)
                if mdef.x_log:
                    ax.set_xscale("log")
                    _value_ticks(ax, xv)
                continue
            X, Y = np.meshgrid(xv, yv)
            xlog = mdef.x_log and np.all(np.asarray(xv) > 0)
            if n == "need":
                cmap = plt.get_cmap("viridis", max(modes) + 1)
                m = ax.pcolormesh(_edges(xv, xlog), _edges(yv, False), np.ma.masked_less(z, 0), cmap=cmap,
                                  vmin=-0.5, vmax=max(modes) + 0.5, shading="flat")
                fig.colorbar(m, ax=ax, label="modes (0: none tested)")
            elif np.isfinite(z).sum() >= 4 and min(z.shape) >= 2:
                lz = np.ma.masked_invalid(np.log10(np.clip(z, 1e-12, None)))
                m = ax.contourf(X, Y, lz, levels=levels, cmap="magma_r", extend="both")
                if c == len(modes) - 1:  # one colour bar per row: the levels are the same in every panel
                    fig.colorbar(m, ax=list(axes[r, :len(modes)]), label="log10 |rel. error|", pad=0.01)
                for lev, ls in ((tol, "-"), (contour_5pc, "--")):
                    if lz.min() < np.log10(lev) < lz.max():
                        ax.contour(X, Y, lz, levels=[np.log10(lev)], colors="k", linestyles=ls, linewidths=1.2)
            else:
                ax.pcolormesh(_edges(xv, xlog), _edges(yv, False), np.log10(np.clip(z, 1e-12, None)),
                              cmap="magma_r", shading="flat", norm=colors.Normalize(-8, 1))
            px = base.get(xdim)
            py = base.get(ydim if ydim != "phi_frac" else "phi_dc")
            if px is not None and py is not None:
                ax.plot(px * _SCALE.get(xdim, (1.0,))[0], py * _SCALE.get(ydim, (1.0,))[0] if ydim != "phi_frac"
                        else py, marker="*", color="c", ms=10, mec="k")
            if xlog:
                ax.set_xscale("log")
                _value_ticks(ax, xv)
            ax.set_xlabel(xlabel, fontsize=8)
            ax.set_ylabel(ylabel, fontsize=8)
            ax.tick_params(labelsize=7)
    at = ", ".join(f"{d} = {ds[d].values[i]:.4g} {ds[d].attrs.get('units', '')}" for d, i in sel.items())
    caption = (f"{mdef.name}: |rel_err_{q}| of the ROM against the FE; solid: {tol:g}, dashed: {contour_5pc:g}; "
               f"star: the paper's point; {blank} blank cells (no equilibrium or a failure: see the status)"
               + (f"; at {at}" if at else ""))
    return fig, caption


def _value_ticks(ax, values, n_max=5):
    """Ticks at (at most ``n_max`` of) the grid's own values on a log axis, no minor labels."""
    from matplotlib.ticker import NullFormatter

    v = np.asarray(values, dtype=float)
    v = v[np.unique(np.linspace(0, v.size - 1, min(n_max, v.size)).round().astype(int))]
    ax.set_xticks(v, [f"{x:.3g}" for x in v])
    ax.xaxis.set_minor_formatter(NullFormatter())


def _edges(v, log):
    """Cell edges around the values ``v`` (geometric midpoints on a log axis)."""
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] * 0.9, v[0] * 1.1]) if v[0] != 0 else np.array([-0.5, 0.5])
    w = np.log(v) if log else v
    mid = 0.5 * (w[1:] + w[:-1])
    e = np.concatenate([[2 * w[0] - mid[0]], mid, [2 * w[-1] - mid[-1]]])
    return np.exp(e) if log else e


def _png(fig) -> bytes:
    import matplotlib.pyplot as plt

    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    return buf.getvalue()


def write_report(outdir, maps: dict, summary: dict) -> None:
    """``index.html`` and its PNGs in ``outdir`` (each file written atomically)."""
    from ..io import atomic_write_bytes, atomic_write_text
    from .maps import MAPS

    tol = summary["tol"]
    parts = ["<!doctype html><html><head><meta charset='utf-8'><title>deafm ROM validity atlas</title>",
             "<style>body{font-family:sans-serif;max-width:1300px;margin:auto}table{border-collapse:collapse}"
             "td,th{border:1px solid #bbb;padding:2px 6px;font-size:90%}</style></head><body>",
             f"<h1>deafm ROM validity atlas</h1><p>tol = {tol:g} (solid contour); 5 % dashed. "
             f"{'Quick (coarse) grids. ' if summary.get('quick') else ''}"
             f"Total {summary['elapsed_s']:.1f} s.</p>"]
    for name, ds in maps.items():
        mdef = MAPS[name]
        ms = summary["maps"][name]
        parts.append(f"<h2>{html.escape(name)}: {html.escape(mdef.title)}</h2>")
        parts.append(f"<p>File <a href='{name}.nc'>{name}.nc</a>; dims "
                     f"{html.escape(', '.join(f'{d} = {n}' for d, n in ms['dims'].items()))}; FE meshes "
                     f"{ms['fe_meshes']} elements; {ms['elapsed_s']:.1f} s; statuses "
                     f"{html.escape(str(ms['status']))}.</p>")
        parts.append("<table><tr><th>quantity</th><th>fewest modes</th><th>holds to tol</th>"
                     "<th>max |rel err|</th><th>at</th><th>modes needed (count)</th><th>FE est. max</th>"
                     "<th>FE resolves</th></tr>")
        for q, f in ms["findings"].items():
            parts.append("<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in (
                q, f["n_modes_first"], f"{f['first_holds_to_tol']} / {f['points_computed']}",
                f"{f.get('max_abs_rel_err_first', float('nan')):.3g}", f.get("at", ""), f["modes_needed_counts"],
                "-" if f["fe_err_est_max"] is None else f"{f['fe_err_est_max']:.2g}",
                "-" if f["fe_resolved_fraction"] is None else f"{100 * f['fe_resolved_fraction']:.0f} %")) + "</tr>")
        parts.append("</table><ul>" + "".join(f"<li>{html.escape(f['line'])}</li>" for f in ms["findings"].values())
                     + "</ul>")
        for q, label, _ in mdef.quantities:
            fig, caption = map_figure(ds, mdef, q, tol, summary["contours"][1])
            png = f"{name}_{q}.png"
            atomic_write_bytes(outdir / png, _png(fig))
            parts.append(f"<figure><img src='{png}' alt='{html.escape(label)}' style='max-width:100%'>"
                         f"<figcaption>{html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>\n")
    atomic_write_text(outdir / "index.html", "\n".join(parts))
