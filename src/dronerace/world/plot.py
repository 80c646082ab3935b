"""Top and side views of a world: primitives as filled outlines, waypoints as rectangles with normals.

``show_track`` backs ``dronerace track show``. Figures are built with the Agg canvas directly, so
importing this module changes no global matplotlib state.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import torch
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from dronerace.errors import DroneraceError
from dronerace.sim.frames import quat_rotate
from dronerace.world.levels import LEVELS, load_level, random_world
from dronerace.world.scene import Kind, Scene, Tag
from dronerace.world.tracks import list_tracks, load_track
from dronerace.world.waypoints import Waypoints
from dronerace.world.world import World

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
        raise DroneraceError(f"unknown view {view!r}; choose one of {', '.join(VIEWS)}")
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


def show_track(file: str | None, level: int | None, seed: int, out: Path | None) -> Path:
    """Save a PNG with a top and a side view of a track file / shipped track, or of a random
    level-N world drawn with ``seed``. Returns the PNG path (default ``<name>.png`` in the cwd, or
    in ``out`` when that is a folder)."""
    if (file is None) == (level is None):
        raise DroneraceError("track show: give either a track file/name or a level (not both)")
    if file is not None:
        spec = load_track(file)
        world, name = spec.to_world(1), spec.name
        title = f"{spec.name}: {spec.description}" if spec.description else spec.name
    else:
        if level not in LEVELS:
            raise DroneraceError(f"unknown difficulty level {level!r}; choose one of "
                                 f"{', '.join(map(str, LEVELS))} (shipped tracks: {', '.join(list_tracks())})")
        cfg = load_level(level)
        world = random_world(cfg, 1, torch.Generator().manual_seed(seed), "cpu")
        name, title = f"level{level}_seed{seed}", f"{cfg.description} (seed {seed})"
    out = Path(out) if out is not None else Path.cwd() / f"{name}.png"
    if out.is_dir():  # --out DIR: the default file name inside it
        out = out / f"{name}.png"
    if not out.parent.is_dir():
        raise DroneraceError(f"{out}: the folder {out.parent} does not exist")

    fig = Figure(figsize=(13, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    for k, view in enumerate(VIEWS):
        ax = fig.add_subplot(1, 2, k + 1)
        plot_world(ax, world, 0, view)
        ax.set_title(f"{view} view")
    handles = [Patch(color=TAG_COLOURS[t], alpha=0.55, label=TAG_LABELS[t]) for t in Tag
               if bool((world.scene.tag[0][world.scene.active[0]] == t).any())]
    handles += [Line2D([], [], color="red", lw=1.6, label="waypoint with gate"),
                Line2D([], [], color="black", lw=1.0, ls="--", label="waypoint without gate"),
                Line2D([], [], color="black", lw=0.6, ls="-.", label="virtual walls")]
    if math.isfinite(float(world.scene.ground_z[0])):
        handles.append(Line2D([], [], color="dimgray", lw=1.5, label="ground (side view)"))
    fig.legend(handles=handles, loc="outside lower center", ncols=len(handles), fontsize=8)
    fig.suptitle(title)
    try:
        fig.savefig(out, dpi=110, bbox_inches="tight", format="png")
    except OSError as exc:
        raise DroneraceError(f"{out}: cannot write the plot ({exc.strerror or exc})") from None
    return out
