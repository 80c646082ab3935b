"""Figures of an evaluation run, sized for a paper column (3.5 in wide).

Every function returns a :class:`~matplotlib.figure.Figure` on its own Agg canvas (no pyplot,
so no global matplotlib state changes); :func:`save` writes it as PNG. Trajectories are coloured
by speed against one shared colour scale per figure.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib import rc_context
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from dronerace.evaluate.recording import Trajectory
from dronerace.evaluate.stats import Proportion
from dronerace.evaluate.training import CURVES, Scalars, find_curve

COLUMN_IN = 3.5
"""Width of one paper column in inches."""
DPI = 200
STYLE = {"font.size": 7, "axes.titlesize": 7, "axes.labelsize": 7, "xtick.labelsize": 6,
         "ytick.labelsize": 6, "legend.fontsize": 6, "lines.linewidth": 0.8,
         "axes.spines.top": False, "axes.spines.right": False}
SPEED_CMAP = "viridis"

METRIC_LABELS = {
    "safety_margin": "safety margin [m]",
    "safety_margin_body": "body-box margin [m]",
    "motor_cmd_mean": "mean motor cmd",
    "motor_cmd_max": "max motor cmd",
    "speed_mean": "mean speed [m/s]",
    "speed_max": "max speed [m/s]",
    "ang_speed_mean": "mean ang. speed [rad/s]",
    "ang_speed_max": "max ang. speed [rad/s]",
    "lap_time": "lap time [s]",
}
VIOLIN_PANELS = ("safety_margin", "lap_time", "motor_cmd_mean", "motor_cmd_max", "speed_mean",
                 "speed_max", "ang_speed_mean", "ang_speed_max")
"""The paper's Fig. 8 panels (plus lap time), two per row; success rate rides on the first."""


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG."""
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    return path


def metric_violins(groups: Sequence[str], values: dict[str, Sequence[np.ndarray]],
                   success: Sequence[Proportion], xlabel: str = "difficulty level") -> Figure:
    """Violin plot of each metric against the groups (difficulty levels), with the success rate.

    Args:
        groups: G group labels (x axis).
        values: metric name -> G arrays of per-episode values (non-finite ones are skipped).
        success: G success rates, drawn with their 95 % intervals on the first panel.
    """
    names = [n for n in VIOLIN_PANELS if n in values]
    rows = (len(names) + 1) // 2
    with rc_context(STYLE):
        fig, axes = _subplots(rows, 2, figsize=(COLUMN_IN, 1.25 * rows + 0.2), squeeze=False, sharex=True)
        x = np.arange(1, len(groups) + 1)
        for ax, name in zip(axes.flat, names):
            data = [np.asarray(v, dtype=float) for v in values[name]]
            data = [v[np.isfinite(v)] for v in data]
            pos = [xi for xi, v in zip(x, data) if v.size > 1]
            if pos:
                parts = ax.violinplot([v for v in data if v.size > 1], positions=pos, widths=0.8,
                                      showmedians=True, showextrema=False)
                for body in parts["bodies"]:
                    body.set_alpha(0.5)
            for xi, v in zip(x, data):
                if v.size == 1:
                    ax.plot([xi], v, "_", color="C0", markersize=8)
            ax.set_ylabel(METRIC_LABELS[name])
            ax.set_xticks(x, list(groups))
        _overlay_success(axes.flat[0], x, success)
        for ax in axes[-1]:
            ax.set_xlabel(xlabel)
        for ax in list(axes.flat)[len(names):]:
            ax.set_visible(False)
    return fig


def success_bars(labels: Sequence[str], success: Sequence[Proportion]) -> Figure:
    """Success rate of each case (track) as a horizontal bar with its 95 % interval."""
    with rc_context(STYLE):
        fig, ax = _subplots(1, 1, figsize=(COLUMN_IN, 0.2 * len(labels) + 0.6))
        y = np.arange(len(labels))[::-1]
        rate = np.array([p.rate for p in success])
        err = np.array([[p.rate - p.ci_low for p in success], [p.ci_high - p.rate for p in success]])
        ax.barh(y, rate, xerr=err, color="C0", alpha=0.7, error_kw={"elinewidth": 0.7, "capsize": 1.5})
        for yi, p in zip(y, success):
            ax.text(1.02, yi, f"{p.successes}/{p.trials}", va="center", fontsize=5.5)
        ax.set_yticks(y, list(labels))
        ax.set_xlim(0, 1.18)
        ax.set_xticks([0, 0.25, 0.5, 0.75, 1.0])
        ax.set_xlabel("success rate (95 % Wilson interval)")
    return fig


def trajectory_figure(world_drawer, trajectories: Sequence[Trajectory], title: str,
                      speed_max: float | None = None) -> Figure:
    """Top (x-y) and side (x-z) views of one track with trajectories coloured by speed.

    Args:
        world_drawer: ``draw(ax, view)`` that draws the track's gates and obstacles in a view
            (``"top"`` or ``"side"``) and frames the axes (e.g. ``dronerace.world.plot.plot_world``).
        trajectories: the episodes flown on this track.
        title: figure title.
        speed_max: m/s, top of the colour scale (default: the fastest sample).
    """
    with rc_context(STYLE):
        fig, axes = _subplots(2, 1, figsize=(COLUMN_IN, 4.4))
        norm = _speed_norm(trajectories, speed_max)
        for ax, view, (i, j) in zip(axes, ("top", "side"), ((0, 1), (0, 2))):
            world_drawer(ax, view)
            _draw_paths(ax, trajectories, i, j, norm)
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]" if view == "top" else "z [m]")
        axes[0].set_title(title)
        _fit_heights(fig, axes)
        _speed_colorbar(fig, list(axes), norm)
    return fig


def level_samples_figure(drawers: Sequence, trajectories: Sequence[Sequence[Trajectory]],
                         labels: Sequence[str], speed_max: float | None = None) -> Figure:
    """Top views of sample random tracks (one per panel, two per row) with their trajectories."""
    rows = (len(labels) + 1) // 2
    flat = [t for ts in trajectories for t in ts]
    with rc_context(STYLE):
        fig, axes = _subplots(rows, 2, figsize=(COLUMN_IN, 1.75 * rows + 0.3), squeeze=False)
        norm = _speed_norm(flat, speed_max)
        for ax, draw, trajs, label in zip(axes.flat, drawers, trajectories, labels):
            draw(ax, "top")
            _draw_paths(ax, trajs, 0, 1, norm)
            ax.set_title(label)
            ax.tick_params(labelsize=5)
        for ax in list(axes.flat)[len(labels):]:
            ax.set_visible(False)
        _speed_colorbar(fig, [ax for ax in axes.flat if ax.get_visible()], norm)
    return fig


def training_figure(scalars: Scalars) -> Figure | None:
    """The paper's training log panels (episode length, reward, collision and waypoint terms).

    Without any of the curves in :data:`CURVES`, the first four logged series; None for no series.
    """
    found = [(label, c) for key, label in CURVES if (c := find_curve(scalars, key)) is not None]
    if not found:  # a run too short to finish an episode logs only losses: show what it has
        found = [(tag.rsplit("/", 1)[-1], (tag, *scalars[tag])) for tag in sorted(scalars)[:4]]
    if not found:
        return None
    rows = (len(found) + 1) // 2
    with rc_context(STYLE):
        fig, axes = _subplots(rows, 2, figsize=(COLUMN_IN, 1.3 * rows + 0.2), squeeze=False)
        for ax, (label, (tag, steps, vals)) in zip(axes.flat, found):
            ax.plot(steps, vals, color="C0")
            ax.set_title(tag, fontsize=5.5)
            ax.set_ylabel(label)
            ax.set_xlabel("iteration")
        for ax in list(axes.flat)[len(found):]:
            ax.set_visible(False)
    return fig


def _subplots(rows: int, cols: int, figsize: tuple[float, float], **kwargs):
    """A constrained-layout figure on its own Agg canvas, and its axes."""
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, **kwargs)


def _fit_heights(fig: Figure, axes) -> None:
    """Give each stacked equal-aspect view the height its data needs, so no space is wasted."""
    ratios = [max(0.15, float(np.ptp(ax.get_ylim()) / np.ptp(ax.get_xlim()))) for ax in axes]
    axes[0].get_gridspec().set_height_ratios(ratios)
    fig.set_size_inches(COLUMN_IN, min(9.0, 2.9 * sum(ratios) + 1.4))


def _overlay_success(ax, x: np.ndarray, success: Sequence[Proportion]) -> None:
    twin = ax.twinx()
    twin.spines["right"].set_visible(True)
    rate = np.array([p.rate for p in success])
    err = np.array([[p.rate - p.ci_low for p in success], [p.ci_high - p.rate for p in success]])
    twin.errorbar(x, rate, yerr=err, fmt="o-", color="C3", markersize=2.5, capsize=1.5,
                  elinewidth=0.7, label="success rate")
    twin.set_ylim(0, 1.05)
    twin.set_ylabel("success rate", color="C3")
    twin.tick_params(axis="y", colors="C3")


def _speed_norm(trajectories: Sequence[Trajectory], speed_max: float | None) -> Normalize:
    if speed_max is None:
        peaks = [float(t.speed.max()) for t in trajectories if t.speed.numel()]
        speed_max = max(peaks, default=1.0)
    return Normalize(0.0, max(speed_max, 1e-3))


def _draw_paths(ax, trajectories: Sequence[Trajectory], i: int, j: int, norm: Normalize) -> None:
    for t in trajectories:
        p = t.pos_w.numpy()
        if p.shape[0] < 2:
            continue
        seg = np.stack([p[:-1][:, [i, j]], p[1:][:, [i, j]]], axis=1)
        lc = LineCollection(seg, cmap=SPEED_CMAP, norm=norm, linewidths=0.9, alpha=0.9, zorder=7)
        lc.set_array(t.speed.numpy()[1:])
        ax.add_collection(lc)
        ax.plot(p[-1, i], p[-1, j], "x" if t.termination else ".", color="k", markersize=2.5,
                zorder=8)
    ax.autoscale_view()


def _speed_colorbar(fig: Figure, axes: list, norm: Normalize) -> None:
    sm = ScalarMappable(norm=norm, cmap=SPEED_CMAP)
    cb = fig.colorbar(sm, ax=axes, location="bottom", shrink=0.7, aspect=30, pad=0.01)
    cb.set_label("speed [m/s]")
