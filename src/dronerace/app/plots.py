"""Every figure dronerace draws, each on its own Agg canvas (no pyplot, no global matplotlib state).

* Track views: :func:`plot_scene` (primitives as filled outlines, coloured by tag),
  :func:`plot_waypoints` (rectangles with normals), :func:`plot_world` (both, with the virtual walls),
  and :func:`track_views` (the top + side picture of ``dronerace track show`` and ``dronerace fly
  --track --plot``, optionally with a flown path).
* Time series of the scripted manoeuvre (:func:`manoeuvre_figure`, ``dronerace fly --plot``).
* The encoder pretraining's sample grid (:func:`sample_grid`, ``samples.png``).
* The evaluation figures, sized for a paper column (3.5 in wide): :func:`metric_violins`,
  :func:`success_bars`, :func:`trajectory_figure`, :func:`level_samples_figure`,
  :func:`training_figure`; trajectories are coloured by speed against one shared scale per figure.

Every function returns a :class:`~matplotlib.figure.Figure` (from :func:`new_figure`);
:func:`save_png` writes it. Positions are in m, world frame (:mod:`dronerace.sim.frames`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from torch import Tensor

from dronerace.atomic import atomic_path, check_output_folder, check_suffix
from dronerace.cfg import clip, show
from dronerace.errors import DroneraceError
from dronerace.evaluate.recording import Trajectory
from dronerace.evaluate.stats import Proportion
from dronerace.evaluate.training import CURVES, Scalars, find_curve
from dronerace.sim.frames import quat_rotate
from dronerace.world.scene import Kind, Scene, Tag
from dronerace.world.waypoints import Waypoints
from dronerace.world.world import World

COLUMN_IN = 3.5
"""Width of one paper column in inches."""
DPI = 200
STYLE = {"font.size": 7, "axes.titlesize": 7, "axes.labelsize": 7, "xtick.labelsize": 6,
         "ytick.labelsize": 6, "legend.fontsize": 6, "lines.linewidth": 0.8,
         "axes.spines.top": False, "axes.spines.right": False}
SPEED_CMAP = "viridis"
PATH_STEP_M = 0.25
"""m of path between drawn trajectory points (at :data:`COLUMN_IN` and :data:`DPI`, a 40 m track
is about 17 px per m: 4 px)."""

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

VIEWS = {"top": (0, 1), "side": (0, 2)}
"""World axes drawn by each view: top = x-y, side = x-z."""

BORDER = 2.0
"""m: margin around the drawn track."""
TAG_COLOURS = {Tag.GATE: "tab:orange", Tag.TREE: "tab:green", Tag.WALL: "tab:brown",
               Tag.ORBIT: "tab:purple", Tag.TRACK: "tab:blue"}
TAG_LABELS = {Tag.GATE: "gate bars / frames", Tag.TREE: "trees", Tag.WALL: "walls",
              Tag.ORBIT: "orbit obstacles", Tag.TRACK: "track obstacles"}


def _axes_of(view: str) -> tuple[int, int]:
    if view not in VIEWS:
        raise DroneraceError(f"unknown view {show(view, 60)}; choose one of {', '.join(VIEWS)}")
    return VIEWS[view]


def _unit_dirs(n_az: int = 12, n_el: int = 5) -> torch.Tensor:
    """Directions covering the sphere (for round outlines). Returns (n_az * n_el + 2, 3)."""
    az = torch.linspace(0, 2 * math.pi, n_az + 1)[:-1]
    el = torch.linspace(-math.pi / 2, math.pi / 2, n_el + 2)[1:-1]
    a, e = torch.meshgrid(az, el, indexing="ij")
    d = torch.stack((e.cos() * a.cos(), e.cos() * a.sin(), e.sin()), -1).reshape(-1, 3)
    return torch.cat((d, torch.tensor([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])))


def _surface_points(kind: torch.Tensor, pos: torch.Tensor, quat: torch.Tensor, size: torch.Tensor) -> torch.Tensor:
    """Points on (or enclosing) each primitive's surface whose convex hull outlines it.

    kind: (P,); pos, size: (P, 3); quat: (P, 4). Returns (P, K, 3) m, world frame.
    """
    dirs = _unit_dirs()  # (D, 3)
    corners = torch.tensor([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=torch.float32)
    r, hl = size[:, :1, None], size[:, 1:2, None]  # (P, 1, 1)
    ends = torch.stack((torch.zeros_like(size), torch.zeros_like(size)), 1)
    ends[:, 0, 2], ends[:, 1, 2] = size[:, 1], -size[:, 1]
    capsule = (ends.unsqueeze(2) + r.unsqueeze(1) * dirs).reshape(len(kind), -1, 3)  # (P, 2D, 3)
    rim = dirs * torch.tensor([1.0, 1.0, 0.0])  # horizontal parts of the directions, scaled below
    rim = rim / rim.norm(dim=-1, keepdim=True).clamp_min(1e-9)
    cyl = torch.cat((r * rim + hl * torch.tensor([0, 0, 1.0]), r * rim - hl * torch.tensor([0, 0, 1.0])), 1)
    sph = torch.cat((r * dirs, r * dirs), 1)
    box = (corners * size[:, None, :]).repeat(1, capsule.shape[1] // 8 + 1, 1)[:, : capsule.shape[1]]
    local = torch.where((kind == Kind.BOX)[:, None, None], box,
            torch.where((kind == Kind.CAPSULE)[:, None, None], capsule,
            torch.where((kind == Kind.CYLINDER)[:, None, None], cyl, sph)))
    return pos[:, None, :] + quat_rotate(quat[:, None, :].expand(local.shape[:-1] + (4,)), local)


def _outline(points: torch.Tensor, num_dirs: int = 48) -> torch.Tensor:
    """Convex outlines of 2-D point sets: the support point for each of ``num_dirs`` directions, in
    angular order (a convex polygon through the hull vertices). points: (P, K, 2). Returns (P, D, 2)."""
    ang = torch.linspace(0, 2 * math.pi, num_dirs + 1)[:-1]
    dirs = torch.stack((ang.cos(), ang.sin()), -1)  # (D, 2)
    best = (points @ dirs.T).argmax(1)  # (P, D)
    return torch.gather(points, 1, best.unsqueeze(-1).expand(best.shape + (2,)))


def plot_scene(ax: Axes, scene: Scene, env: int = 0, view: str = "top") -> None:
    """Draw the active primitives of one env as filled outlines, coloured by tag, and the ground (side view)."""
    i, j = _axes_of(view)
    if not 0 <= env < scene.num_envs:
        raise DroneraceError(f"env {env} is out of range [0, {scene.num_envs - 1}]")
    s = scene.to("cpu")
    act = s.active[env]
    pts = _surface_points(s.kind[env][act], s.pos_w[env][act], s.quat_w[env][act], s.size[env][act])
    tags = s.tag[env][act]
    polys = _outline(pts[..., [i, j]])
    for tag in Tag:
        mine = polys[tags == tag].numpy()
        if len(mine):
            ax.add_collection(PolyCollection(mine, facecolors=TAG_COLOURS[tag], edgecolors="black",
                                             linewidths=0.3, alpha=0.55, label=TAG_LABELS[tag]))
    ground = float(s.ground_z[env])
    if view == "side" and math.isfinite(ground):
        ax.axhline(ground, color="dimgray", lw=1.5, label="ground")
    ax.autoscale_view()


def plot_waypoints(ax: Axes, waypoints: Waypoints, env: int = 0, view: str = "top") -> None:
    """Draw one env's waypoints: the path through their centres, each rectangle (solid = gate),
    a 1 m normal arrow and the index."""
    i, j = _axes_of(view)
    wp = waypoints.to("cpu")
    centre = wp.pos_w[env][:, [i, j]].numpy()
    corners = wp.corners_w()[env][..., [i, j]].numpy()  # (G, 4, 2)
    normal = wp.normal_w()[env][:, [i, j]].numpy()
    ax.plot(centre[:, 0], centre[:, 1], color="gray", lw=0.8, ls=":", zorder=3)
    for k in range(wp.num_waypoints):
        loop = np.vstack((corners[k], corners[k][:1]))
        gate = bool(wp.gate[env, k])
        ax.plot(loop[:, 0], loop[:, 1], color="red" if gate else "black", lw=1.6 if gate else 1.0,
                ls="-" if gate else "--", zorder=4)
        ax.annotate("", xy=centre[k] + normal[k], xytext=centre[k],
                    arrowprops=dict(arrowstyle="->", color="red", lw=1.0), zorder=5)
        ax.annotate(str(k), centre[k], textcoords="offset points", xytext=(4, 4), fontsize=8, zorder=6)


def plot_world(ax: Axes, world: World, env: int = 0, view: str = "top") -> None:
    """Scene, waypoints and the virtual-wall box of one env."""
    plot_scene(ax, world.scene, env, view)
    plot_waypoints(ax, world.waypoints, env, view)
    i, j = _axes_of(view)
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    lo, hi = world.bounds_lo_w[env].cpu(), world.bounds_hi_w[env].cpu()
    ax.plot([lo[i], hi[i], hi[i], lo[i], lo[i]], [lo[j], lo[j], hi[j], hi[j], lo[j]],
            color="black", lw=0.6, ls="-.", label="virtual walls")
    # frame the track, not the (much larger) virtual walls; walls inside the frame stay visible
    ax.set_xlim(x0 - BORDER, x1 + BORDER)
    ax.set_ylim(y0 - BORDER, y1 + BORDER)
    names = "xyz"
    ax.set_xlabel(f"{names[i]} [m]")
    ax.set_ylabel(f"{names[j]} [m]")
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, lw=0.3)


def new_figure(rows: int, cols: int, figsize: tuple[float, float], layout: str | None = "constrained",
               **subplots_kw) -> tuple[Figure, np.ndarray | Axes]:
    """A figure on its own Agg canvas and its ``rows`` x ``cols`` axes (``Figure.subplots``).

    Args:
        figsize: (width, height) in inches.
        layout: matplotlib layout engine (``"constrained"``, ``"tight"`` or None).
    """
    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, **subplots_kw)


def check_plot_path(path: Path) -> Path:
    """``path`` if a PNG can be written there (a .png name, an existing writable folder), else a DroneraceError."""
    if path.is_dir():
        raise DroneraceError(f"plot path {clip(str(path), 200)} is a directory; give a file name such as "
                             f"{clip(str(path / 'fly.png'), 200)}")
    check_suffix(path, (".png",), "--plot", "the plot is a PNG image")  # --plot policy.pt overwrote a checkpoint
    check_output_folder(path, "--plot")
    if not os.access(path.parent, os.W_OK):
        raise DroneraceError(f"cannot write the plot to {clip(str(path), 200)}: folder {clip(str(path.parent), 200)} "
                             "is not writable")
    return path


def save_png(fig: Figure, path: Path, dpi: int = DPI) -> Path:
    """Write ``fig`` as PNG at ``dpi`` (cropped to its content), atomically (a full disk leaves no
    truncated PNG); an unwritable path is a DroneraceError."""
    with atomic_path(Path(path), "the plot") as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight", format="png")
    return Path(path)



TRACK_VIEWS_IN = (13.0, 6.5)
"""in: (width, largest height) of :func:`track_views`; the height shrinks to fit flat tracks."""


def track_views(world: World, title: str, path_w: Tensor | None = None, env: int = 0) -> Figure:
    """Top and side view of one env's world side by side, with a legend of what is drawn.

    Args:
        title: figure title.
        path_w: (T, 3) m, world frame: a flown path drawn over both views; None for none.
    """
    fig, axes = new_figure(1, 2, (TRACK_VIEWS_IN[0], TRACK_VIEWS_IN[1]))
    for ax, view in zip(axes, VIEWS):
        plot_world(ax, world, env, view)
        if path_w is not None:
            i, j = VIEWS[view]
            xyz = path_w.cpu()
            ax.plot(xyz[:, i], xyz[:, j], lw=1.2, color="tab:blue", zorder=7)
        ax.set_title(f"{view} view")
    # a flat track needs less height than a square one: no empty bands above and below the views
    aspect = max(float(np.ptp(ax.get_ylim()) / np.ptp(ax.get_xlim())) for ax in axes)
    fig.set_size_inches(TRACK_VIEWS_IN[0], min(TRACK_VIEWS_IN[1], 6.0 * aspect + 1.8))
    scene = world.scene
    handles = [Patch(color=TAG_COLOURS[t], alpha=0.55, label=TAG_LABELS[t]) for t in Tag
               if bool((scene.tag[env][scene.active[env]] == t).any())]
    handles += [Line2D([], [], color="red", lw=1.6, label="waypoint with gate"),
                Line2D([], [], color="black", lw=1.0, ls="--", label="waypoint without gate"),
                Line2D([], [], color="black", lw=0.6, ls="-.", label="virtual walls")]
    if math.isfinite(float(scene.ground_z[env])):
        handles.append(Line2D([], [], color="dimgray", lw=1.5, label="ground (side view)"))
    if path_w is not None:
        handles.append(Line2D([], [], color="tab:blue", lw=1.2, label="drone"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8)
    fig.suptitle(title)
    return fig


MOTOR_NAMES = ("rear-right", "front-right", "rear-left", "front-left")
"""Labels of the four ``motor_cmd`` columns of a ``StepTrace``, in order."""


def manoeuvre_figure(t_s: Sequence[float], pos_w: Tensor, rate_b: Tensor, rate_sp_b: Tensor, motor_cmd: Tensor,
                     phase_starts_s: Sequence[float], title: str) -> Figure:
    """Position, body rates against the commanded rates, and motor commands over time.

    Args:
        t_s: (T,) s, time of each sample.
        pos_w: (T, 3) m, world frame. rate_b, rate_sp_b: (T, 3) rad/s, body frame (FLU).
        motor_cmd: (T, 4) in [0, 1], in :data:`MOTOR_NAMES` order.
        phase_starts_s: s, phase boundaries drawn as vertical lines (those before the end).
    """
    fig, axes = new_figure(3, 1, (9, 9), layout="tight", sharex=True)
    for i, name in enumerate("xyz"):
        axes[0].plot(t_s, pos_w[:, i], label=name)
    axes[0].set_ylabel("position, world [m]")
    for i, (name, color) in enumerate(zip(("roll x", "pitch y", "yaw z"), ("C0", "C1", "C2"))):
        axes[1].plot(t_s, rate_b[:, i], color=color, label=f"{name}")
        axes[1].plot(t_s, rate_sp_b[:, i], color=color, linestyle="--", label=f"{name} commanded")
    axes[1].set_ylabel("body rate, FLU [rad/s]")
    for i, name in enumerate(MOTOR_NAMES):
        axes[2].plot(t_s, motor_cmd[:, i], label=name)
    axes[2].set_ylabel("motor command")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        for start in phase_starts_s:
            if start < t_s[-1]:
                ax.axvline(start, color="0.8", linewidth=0.8)
        ax.legend(loc="upper right", fontsize=7, ncol=3)
        ax.grid(alpha=0.3)
    axes[0].set_title(title)
    return fig


def sample_grid(depth: Tensor, collision: Tensor, recon: Tensor) -> Figure:
    """Rows = samples; columns = input depth, collision target, reconstruction, each (B, 1, H, W) in [0, 1]."""
    rows = depth.shape[0]
    fig, axes = new_figure(rows, 3, (7.5, 1.4 * rows + 0.4), layout="tight", squeeze=False)
    for r in range(rows):
        for c, (img, title) in enumerate(((depth, "depth"), (collision, "collision target"), (recon, "reconstruction"))):
            ax = axes[r][c]
            ax.imshow(img[r, 0].numpy(), cmap="viridis", vmin=0.0, vmax=1.0)
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(title, fontsize=9)
    return fig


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
        fig, axes = new_figure(rows, 2, figsize=(COLUMN_IN, 1.25 * rows + 0.2), squeeze=False, sharex=True)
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
        fig, ax = new_figure(1, 1, figsize=(COLUMN_IN, 0.2 * len(labels) + 0.6))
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
            (``"top"`` or ``"side"``) and frames the axes (e.g. :func:`plot_world`).
        trajectories: the episodes flown on this track.
        title: figure title.
        speed_max: m/s, top of the colour scale (default: the fastest sample).
    """
    with rc_context(STYLE):
        fig, axes = new_figure(2, 1, figsize=(COLUMN_IN, 4.4))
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
        fig, axes = new_figure(rows, 2, figsize=(COLUMN_IN, 1.75 * rows + 0.3), squeeze=False)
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
        fig, axes = new_figure(rows, 2, figsize=(COLUMN_IN, 1.3 * rows + 0.2), squeeze=False)
        for ax, (label, (tag, steps, vals)) in zip(axes.flat, found):
            ax.plot(steps, vals, color="C0")
            ax.set_title(tag, fontsize=5.5)
            ax.set_ylabel(label)
            ax.set_xlabel("iteration")
        for ax in list(axes.flat)[len(found):]:
            ax.set_visible(False)
    return fig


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
        keep = _path_points(p[:, [i, j]], PATH_STEP_M)
        q = p[keep][:, [i, j]]
        seg = np.stack([q[:-1], q[1:]], axis=1)
        lc = LineCollection(seg, cmap=SPEED_CMAP, norm=norm, linewidths=0.9, alpha=0.9, zorder=7)
        lc.set_array(t.speed.numpy()[keep[1:]])
        ax.add_collection(lc)
        ax.plot(p[-1, i], p[-1, j], "x" if t.termination else ".", color="k", markersize=2.5,
                zorder=8)
    ax.autoscale_view()


def _path_points(p: np.ndarray, step: float) -> np.ndarray:
    """Indices of the points of a (K, 2) path drawn: the first, then the first point of each
    further ``step`` of arc length, and the last (at 250 Hz a lap is thousands of points, and
    matplotlib pays per segment: a figure of 100 laps took 12 s)."""
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))
    first = np.flatnonzero(np.diff(np.floor(arc / step), prepend=-1.0) > 0)
    return first if first[-1] == len(p) - 1 else np.append(first, len(p) - 1)


def _speed_colorbar(fig: Figure, axes: list, norm: Normalize) -> None:
    sm = ScalarMappable(norm=norm, cmap=SPEED_CMAP)
    cb = fig.colorbar(sm, ax=axes, location="bottom", shrink=0.7, aspect=30, pad=0.01)
    cb.set_label("speed [m/s]")
