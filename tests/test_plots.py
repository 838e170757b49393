"""Plots: files are real PNGs written atomically; axes carry labelled units; data are drawn as given."""

import re
import struct

import numpy as np
import pytest

from deafm import presets
from deafm.plots import (new_figure, plot_backbone, response_figure, plot_fft, plot_frc, plot_phase, plot_poincare,
                             plot_static_curve, plot_time_history, save_figure)
from deafm.results import StaticCurve, Trajectory

UNITS = re.compile(r"\((-|s|nm|m)\)\s*$")


@pytest.fixture
def traj():
    t = np.linspace(0, 60, 3001)
    W = 1e-4 * np.cos(2.0 * t) * (1 + 0.2 * np.cos(np.sqrt(2) * t))
    Wd = np.gradient(W, t)
    p = presets.paper()
    return Trajectory(t=t, W=W, Wdot=Wd, tip=-2 * W * p.L, gap=p.Z + 2 * W * p.L, event=None, params=p)


def _assert_units(ax):
    for lab in (ax.get_xlabel(), ax.get_ylabel()):
        assert UNITS.search(lab), f"axis label without units: {lab!r}"


def test_all_plots_and_png_file(tmp_path, traj):
    fig, axs = new_figure(2, 4, figsize=(12, 6))
    axs = axs.ravel()
    plot_time_history(axs[0], traj, quantity="tip", seconds=True)
    plot_phase(axs[1], traj, t_min=10.0)
    plot_poincare(axs[2], traj, period=np.pi)
    plot_fft(axs[3], traj)
    a0 = np.linspace(0, 1e-3, 20)
    plot_backbone(axs[4], a0, 41.1 * (1 - 1e3 * a0**2))
    sig = np.linspace(-1, 1, 41)
    plot_frc(axs[5], sig, np.abs(sig) + 0.1, stable=sig < 0.3)
    Z = np.linspace(20e-9, 5e-9, 30)
    curve = StaticCurve(Z=Z, delta=0.9 * Z, stable=Z > 8e-9, folds=[(7e-9, 6e-9)])
    plot_static_curve(axs[6], curve, label="ROM")
    plot_time_history(axs[7], traj.t, traj.W)
    for ax in axs:
        _assert_units(ax)
    path = save_figure(fig, tmp_path / "sub" / "all.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    w, h = struct.unpack(">II", data[16:24])
    assert (w, h) == (12 * 150, 6 * 150)  # figsize x dpi
    # eight panels of lines and text are tens of kB; an empty or failed render is ~ a few kB
    assert len(data) > 30_000
    assert [p.name for p in path.parent.iterdir()] == ["all.png"]  # no temporary file left behind


def test_data_drawn_in_stated_units(traj):
    fig, ax = new_figure()
    plot_time_history(ax, traj, quantity="gap")
    line = ax.get_lines()[0]
    np.testing.assert_allclose(line.get_ydata(), traj.gap * 1e9)
    assert "nm" in ax.get_ylabel()
    fig, ax = new_figure()
    Z = np.linspace(20e-9, 5e-9, 30)
    st = Z > 8e-9
    plot_static_curve(ax, StaticCurve(Z=Z, delta=0.9 * Z, stable=st, folds=[]))
    lines = ax.get_lines()
    # one solid stable run and one dashed unstable run, sharing the switch point
    assert [ln.get_linestyle() for ln in lines] == ["-", "--"]
    assert len(lines[0].get_xdata()) + len(lines[1].get_xdata()) == Z.size + 1
    np.testing.assert_allclose(lines[0].get_xdata()[0], 20.0)


def test_fft_peak_where_the_signal_is(traj):
    fig, ax = new_figure()
    plot_fft(ax, traj.t, np.cos(3.0 * traj.t), log=False)
    x, y = ax.get_lines()[0].get_data()
    assert abs(x[np.argmax(y)] - 3.0) < 2 * np.pi / 60  # within one bin


def test_response_figure(tmp_path, traj):
    fig = response_figure(traj, period=np.pi, t_min=10.0, title="test")
    assert len(fig.axes) == 4
    for ax in fig.axes:
        _assert_units(ax)
    # panel (c) holds the stroboscopic points t = k pi >= 10 inside [0, 60]: k = 4..19
    assert fig.axes[2].collections[0].get_offsets().shape == (16, 2)
    assert len(response_figure(traj).axes) == 3
    assert save_figure(fig, tmp_path / "r.png").stat().st_size > 10_000


def test_bad_input(tmp_path, traj):
    fig, ax = new_figure()
    with pytest.raises(ValueError, match="path"):
        save_figure(fig, tmp_path / "x.jpg2")
    with pytest.raises(ValueError, match="quantity"):
        plot_time_history(ax, traj, quantity="speed")
    with pytest.raises(ValueError, match="period"):
        plot_poincare(ax, traj)
    with pytest.raises(ValueError, match="equal length"):
        plot_backbone(ax, np.ones(3), np.ones(4))
    with pytest.raises(ValueError, match="stable"):
        plot_frc(ax, np.ones(3), np.ones(3), stable=[True])


def test_render_draws_once_and_gives_the_same_image(monkeypatch):
    """After tight_layout, savefig would draw twice (a layout pass for the placeholder engine it
    leaves, then the rendering); render drops the placeholder: one draw, the same PNG bytes."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from deafm.plots import new_figure, render

    def make():  # as the verification figures are made: no engine, then tight_layout
        fig = Figure(figsize=(5, 3))
        FigureCanvasAgg(fig)
        ax = fig.subplots()
        ax.semilogy(np.linspace(0, 1, 50), np.geomspace(1e-9, 1e-6, 50), label="x")
        ax.set_title("t")
        ax.legend()
        fig.tight_layout()
        return fig

    fig = make()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)  # matplotlib's own path, for the reference bytes
    draws = []
    real = Figure.draw
    monkeypatch.setattr(Figure, "draw", lambda self, r: draws.append(1) or real(self, r))
    out = render(make(), "png", dpi=80)
    assert len(draws) == 1
    assert out == buf.getvalue()
    # a real layout engine is kept (new_figure's constrained layout needs its pass)
    fig, ax = new_figure()
    render(fig, "png", dpi=50)
    assert fig.get_layout_engine() is not None
