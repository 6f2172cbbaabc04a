"""Figures for reports, with matplotlib's object API (no pyplot state, Agg canvas).

Each function returns the :class:`matplotlib.figure.Figure` and, given ``path``, saves
it there (PNG at 120 dpi) through a temporary name.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

DPI = 120


def _new(figsize=(7.0, 4.0), ncols: int = 1) -> tuple[Figure, list]:
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, ncols, squeeze=False)[0]
    return fig, list(axes)


def _save(fig: Figure, path: str | os.PathLike | None) -> Figure:
    if path is not None:
        path = Path(path)
        tmp = path.with_name(path.stem + ".part" + path.suffix)
        fig.savefig(tmp, dpi=DPI)
        os.replace(tmp, path)
    return fig


def _label(da: xr.DataArray, fallback: str) -> str:
    name = da.attrs.get("long_name", da.name or fallback)
    units = da.attrs.get("units")
    return f"{name} [{units}]" if units else str(name)


def timeseries_figure(
    sim: Mapping[str, xr.DataArray],
    lab: xr.DataArray | None = None,
    band: tuple[xr.DataArray, xr.DataArray] | None = None,
    *,
    title: str = "",
    lab_label: str = "laboratory",
    band_label: str = "laboratory band",
    dim: str = "time",
    path: str | os.PathLike | None = None,
) -> Figure:
    """Simulated series (one line per run) against the lab, with the lab's band shaded.

    With a lab series the x range is the overlap of the lab's record and the runs (what
    the metrics compare); outside it nothing is drawn."""
    fig, (ax,) = _new()
    span = None
    if lab is not None and sim:  # metrics are over the overlap: show that span
        t_sim = np.concatenate([da[dim].values for da in sim.values()])
        t0 = max(lab[dim].values.min(), t_sim.min())
        t1 = min(lab[dim].values.max(), t_sim.max())
        if t1 > t0:
            pad = 0.03 * (t1 - t0)
            span = (t0 - pad, t1 + pad)

    def shown(da: xr.DataArray) -> xr.DataArray:
        if span is None:
            return da
        t = da[dim]
        return da.where((t >= span[0]) & (t <= span[1]), drop=True)

    if band is not None:
        lo, hi = shown(band[0]), shown(band[1])
        ax.fill_between(lo[dim].values, lo.values, hi.values, color="0.8", label=band_label)
    if lab is not None:
        lab_ = shown(lab)
        # a few digitized points are shown as points, a sampled record as a line
        style = {"ls": "none", "marker": "o", "ms": 4} if lab_.size < 100 else {"lw": 1.2}
        ax.plot(lab_[dim].values, lab_.values, color="k", label=lab_label, **style)
    for label, da in sim.items():
        da_ = shown(da)
        ax.plot(da_[dim].values, da_.values, lw=1.0, label=label)
    if span is not None:
        ax.set_xlim(*span)
    ref = lab if lab is not None else next(iter(sim.values()), None)
    if ref is not None:
        ax.set_ylabel(_label(ref, "value"))
        ax.set_xlabel(_label(ref[dim], dim) if dim in ref.coords else dim)
    ax.set_title(title, fontsize="medium")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    return _save(fig, path)


def velocity_field_figure(
    sim: Mapping[str, np.ndarray],
    lab: Mapping[str, np.ndarray] | None = None,
    *,
    title: str = "",
    path: str | os.PathLike | None = None,
) -> Figure:
    """Horizontal velocity on the ADV grid, simulated and measured side by side.

    ``sim`` and ``lab`` hold arrays ``x``, ``y``, ``u``, ``v`` (m, m/s) of the grid points.
    Both panels share one colour scale of the speed and one arrow scale, so equal arrows
    and colours mean equal velocities.
    """
    panels = [("simulation", sim)] + ([("laboratory", lab)] if lab is not None else [])
    fig, axes = _new(figsize=(5.0 * len(panels) + 1.0, 4.5), ncols=len(panels))
    speeds = [np.hypot(p["u"], p["v"]) for _, p in panels]
    vmax = float(np.nanmax([np.nanmax(s) for s in speeds])) or 1.0
    norm = Normalize(0.0, vmax)
    xs = np.concatenate([np.asarray(p["x"], float) for _, p in panels])
    ys = np.concatenate([np.asarray(p["y"], float) for _, p in panels])
    span = max(np.ptp(xs), np.ptp(ys)) or 1.0
    pad = 0.08 * span
    # One arrow scale: the fastest point's arrow is 8 % of the grid's extent.
    scale = vmax / (0.08 * span)
    quiv = None
    for ax, (name, p), s in zip(axes, panels, speeds, strict=True):
        quiv = ax.quiver(
            p["x"], p["y"], p["u"], p["v"], s, cmap="viridis", norm=norm,
            scale=scale, scale_units="xy", angles="xy", width=0.006,
        )  # fmt: skip
        ax.set_xlim(xs.min() - pad, xs.max() + pad)
        ax.set_ylim(ys.min() - pad, ys.max() + pad)
        ax.set_aspect("equal")
        ax.set_title(name)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    fig.colorbar(quiv, ax=axes, label="speed [m/s]")
    fig.suptitle(title)
    return _save(fig, path)


def convergence_figure(
    fits: Mapping[str, Mapping[str, Sequence[float] | float]],
    *,
    error_label: str = "error",
    title: str = "",
    path: str | os.PathLike | None = None,
) -> Figure:
    """Error against particle spacing on log axes, one series per group of runs.

    ``fits`` maps a label to ``{"dp": [...], "error": [...]}`` and, optionally, the fitted
    ``order`` p and ``constant`` C of ``e = C dp^p`` (validation.metrics.observed_order),
    drawn as a dashed line of the series' colour."""
    fig, (ax,) = _new(figsize=(6.0, 4.2))
    for i, (label, f) in enumerate(fits.items()):
        dp = np.asarray(f["dp"], float)
        error = np.asarray(f["error"], float)
        colour = f"C{i % 10}"
        ax.loglog(dp, error, "o", color=colour, label=label)
        if f.get("order") is not None and f.get("constant") is not None:
            xs = np.geomspace(dp.min(), dp.max(), 50)
            ax.loglog(xs, f["constant"] * xs ** f["order"], "--", color=colour,
                      label=f"fit: p = {f['order']:.2f}")  # fmt: skip
    ax.set_xlabel("particle spacing dp [m]")
    ax.set_ylabel(error_label)
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small")
    return _save(fig, path)


def speed_error_figure(
    costs: Mapping[str, Sequence[float]],
    error: Sequence[float],
    pareto: Mapping[str, Sequence[bool]],
    *,
    labels: Sequence[str] | None = None,
    error_label: str = "error",
    title: str = "",
    path: str | os.PathLike | None = None,
) -> Figure:
    """Cost against error, one panel per cost (e.g. wall time, GPU-hours), with the
    Pareto front (runs no other run beats in both cost and error) joined and marked."""
    fig, axes = _new(figsize=(5.0 * len(costs), 4.0), ncols=len(costs))
    error = np.asarray(error, float)
    for ax, (cost_name, cost) in zip(axes, costs.items(), strict=True):
        cost = np.asarray(cost, float)
        front = np.asarray(pareto[cost_name], bool)
        ax.scatter(error, cost, color="0.5", label="runs")
        if front.any():
            order = np.argsort(error[front])
            ax.plot(error[front][order], cost[front][order], "o-", color="C3", label="Pareto front")
        if labels is not None:
            for e, c, lab in zip(error, cost, labels, strict=True):
                ax.annotate(lab, (e, c), fontsize="x-small", xytext=(3, 3),
                            textcoords="offset points")  # fmt: skip
        ax.set_xlabel(error_label)
        ax.set_ylabel(cost_name)
        if np.all(cost > 0):
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    fig.suptitle(title)
    return _save(fig, path)
