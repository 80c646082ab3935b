"""The obstacle manager (paper §III-C, original §10): gate bars, trees, walls and orbiting obstacles
anchored to a generated track segment, batched over envs.

Segments j = 0 .. G-3 (the flown ones, 0 -> 1 -> ... -> G-2) carry obstacles. With ρ_k the
obstacle-free radius of waypoint k and r_j the distance from waypoint j to j+1::

    r_min_j = ρ_j,  r_max_j = max(r_j - ρ_{j+1}, r_min_j),  range_j = r_max_j - r_min_j,
    mean_j = (r_min_j + r_max_j) / 2

Every slot exists in every env (a fixed P per config); unused or cleared obstacles have
``active = False``.

Blockers (``blocker_share > 0``, not in the paper) are one wall slot per flown segment, placed
across the straight line between the segment's waypoints: the obstacle-free spheres above keep
every paper obstacle 3-4 m from a gate, while hand-made tracks put walls 1.75 m behind theirs.
Cages and poles (``dressing``, not in the paper either) go right at the gates of waypoints 1..G-2:
a wireframe around the gate, a cylinder behind it. The structured segment kinds (``kinds``, not in
the paper) add their envs' cages and blockers to these, and their own poles across the line and walls
round the gates (:mod:`dronerace.world.kind_obstacles`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.sim.frames import quat_from_euler, quat_mul, quat_normalize, quat_rotate, rot_x
from dronerace.world import shapes
from dronerace.world.config import ObstacleCfg, ShapeSizeCfg
from dronerace.world.gate_box import gate_half_extents, gate_reach, keep_free_boxes
from dronerace.world.kind_config import SegmentKind, SegmentKindsCfg
from dronerace.world.kind_obstacles import place_frames, place_line_poles
from dronerace.world.sampling import normal, uniform
from dronerace.world.scene import Scene, Tag
from dronerace.world.shapes import Prims
from dronerace.world.waypoints import Waypoints

ON_SPHERE_TOL = 2e-5
"""m: an obstacle origin this close to an obstacle-free sphere counts as on it (cleared). An obstacle
placed at exactly the free radius (range_j = 0) lands within ~1e-6 m of the sphere in float32 (measured
on the level-4 worlds; a few ulp at 100 m), on either side depending on the CPU's vector units; a
random draw landing within 20 µm of it is rare (nearest seen: 37 µm)."""
ORBIT_SHAPES = ("box", "capsule", "wireframe", "cylinder", "hollow_cuboid", "sphere")
"""Orbit pools, in slot order."""

_PRIMS_PER_SHAPE = {"box": 1, "capsule": 1, "wireframe": shapes.PRIMS_PER_WIREFRAME, "cylinder": 1,
                    "hollow_cuboid": shapes.PRIMS_PER_HOLLOW_CUBOID, "sphere": 1}


def orbit_pools(cfg: ObstacleCfg) -> dict[str, int]:
    """Orbit slots per shape, in slot order."""
    return {name: getattr(cfg.num_orbit, name) for name in ORBIT_SHAPES}


def num_prims(cfg: ObstacleCfg, num_waypoints: int, kinds: SegmentKindsCfg | None = None) -> int:
    """P of the scenes that :func:`place_obstacles` returns for this config (and these segment kinds)."""
    orbit = sum(n * _PRIMS_PER_SHAPE[s] for s, n in orbit_pools(cfg).items())
    n_gate = num_waypoints - 2  # also the number of flown segments
    per_group = {"blockers": 1, "cages": shapes.PRIMS_PER_WIREFRAME, "poles": 1, "line_poles": 1,
                 "frames": shapes.PRIMS_PER_HOLLOW_CUBOID}
    extra = sum(per_group[name] for name, on in _groups(cfg, kinds).items() if on)
    return (shapes.PRIMS_PER_GATE * n_gate + shapes.PRIMS_PER_TREE * cfg.num_trees
            + cfg.num_walls + orbit + n_gate * extra)


def _groups(cfg: ObstacleCfg, kinds: SegmentKindsCfg | None) -> dict[str, bool]:
    """Which of the optional slot groups (one slot set per gate or flown segment) a scene holds, in slot order."""
    k = kinds or SegmentKindsCfg()
    return {"blockers": cfg.blocker_share > 0 or k.walls.share > 0,
            "cages": cfg.dressing.cage_share > 0 or k.cages.share > 0,
            "poles": cfg.dressing.pole_share > 0,
            "line_poles": k.line_poles.share > 0,
            "frames": k.frames.share > 0 or (k.vertical.share > 0 and k.vertical.floor_share > 0)}


def _share(base: float, kind: Tensor | None, of: SegmentKind) -> float | Tensor:
    """Per-env probability of an optional obstacle: 1 in the envs of kind ``of``, else ``base``.

    kind: (N,) long, or None when no kind is drawn (then ``base`` itself). Returns a float or (N, 1).
    """
    return base if kind is None else torch.where(kind == of, 1.0, base).unsqueeze(-1)


def free_radius(waypoints: Waypoints, extra_clearance: float) -> Tensor:
    """ρ = full diagonal + extra clearance, per waypoint (original §10.3). Returns (N, G) m."""
    return torch.sqrt(waypoints.width**2 + waypoints.height**2) + extra_clearance


def segment_ranges(rho: Tensor, r: Tensor) -> tuple[Tensor, Tensor]:
    """Distance band from waypoint j where segment j's obstacles go.

    rho: (N, S+1) m, free radii of waypoints 0..S; r: (N, S) m, segment lengths.
    Returns r_min, r_max: (N, S) m.
    """
    r_min = rho[:, :-1]
    return r_min, torch.maximum(r - rho[:, 1:], r_min)


def obstacle_counts(cfg: ObstacleCfg, r_min: Tensor, r_max: Tensor, r: Tensor,
                    scale: Tensor | float = 1.0) -> dict[str, Tensor]:
    """Active obstacles per category (original §10.5): ceil, then clamped to the pool. Returns (N,) long each.

    scale: (N,) or scalar factor on every count after the pool cap (``density_scale``).
    """
    rng, mean = r_max - r_min, 0.5 * (r_max + r_min)
    raw = {
        "tree": rng.sum(-1) * cfg.tree_density,
        "wall": r.square().sum(-1) * cfg.wall_density,
        "orbit": 4.0 * math.pi * mean.square().sum(-1) * cfg.orbit_density,
    }
    pools = {"tree": cfg.num_trees, "wall": cfg.num_walls, "orbit": sum(orbit_pools(cfg).values())}
    counts = {k: torch.ceil(v - 1e-6).clamp(0, pools[k]) for k, v in raw.items()}
    # the scale thins the level's actual obstacles: applied after the pool cap, which most
    # level-2..4 segments reach (scaling the raw density first would leave them full)
    return {k: torch.ceil(c * scale - 1e-6).clamp(max=pools[k]).long() for k, c in counts.items()}


def _segments_of(rank: Tensor, total: Tensor, weight: Tensor) -> Tensor:
    """Segment of each used slot: ranks 0..total-1 are split in proportion to ``weight``.

    rank: (N, M) long, order in which slots are used; total: (N,) long; weight: (N, S) >= 0.
    Returns (N, M) long in 0..S-1 (meaningless for ranks >= total).
    """
    frac = weight.cumsum(-1) / weight.sum(-1, keepdim=True).clamp_min(1e-9)
    bounds = torch.round(frac[:, :-1] * total.unsqueeze(-1).float())  # (N, S-1) first rank of segment j+1
    return (rank.unsqueeze(-1).float() >= bounds.unsqueeze(1)).sum(-1)


def _gather(x: Tensor, seg: Tensor) -> Tensor:
    """x: (N, S, ...) per segment -> (N, M, ...) per slot, by seg (N, M)."""
    idx = seg.reshape(seg.shape + (1,) * (x.dim() - 2)).expand(seg.shape + x.shape[2:])
    return torch.gather(x, 1, idx)


def _orbit_prims(name: str, s: ShapeSizeCfg, lead: tuple[int, ...], gen: torch.Generator,
                 device: torch.device | str) -> Prims:
    def u(rng: tuple[float, float], *extra: int) -> Tensor:
        return uniform(gen, lead + extra, rng[0], rng[1], device)

    match name:
        case "box":
            return shapes.box(u(s.box, 3))
        case "capsule":
            return shapes.capsule(u(s.capsule_radius), u(s.capsule_length))
        case "wireframe":
            return shapes.wireframe(u(s.wireframe, 3), u(s.wireframe_bar))
        case "cylinder":
            return shapes.cylinder(u(s.cylinder_radius), u(s.cylinder_length))
        case "hollow_cuboid":
            inner = u(s.hollow_inner, 2)
            return shapes.hollow_cuboid(u(s.hollow_depth), inner, inner + u(s.hollow_extra, 2))
        case "sphere":
            return shapes.sphere(u(s.sphere_radius))
    raise ValueError(f"unknown orbit shape {name!r}")


def _wall_prims(s: ShapeSizeCfg, lead: tuple[int, ...], gen: torch.Generator, device: torch.device | str) -> Prims:
    lo, hi = torch.tensor(s.wall_lo, device=device), torch.tensor(s.wall_hi, device=device)
    return shapes.box(uniform(gen, lead + (3,), lo, hi, device))


@dataclass
class _Segments:
    """The flown segments j = 0..S-1 of every env, shared by the placement functions."""

    pos_w: Tensor
    """(N, S, 3) m: waypoint j, the segment origin."""
    quat_w: Tensor
    """(N, S, 4): segment frame Q_j, x toward waypoint j+1."""
    x_w: Tensor
    """(N, S, 3): its x-axis."""
    r: Tensor
    """(N, S) m: segment length."""
    r_min: Tensor
    """(N, S) m."""
    r_max: Tensor
    """(N, S) m."""


def place_obstacles(cfg: ObstacleCfg, waypoints: Waypoints, rel_params: dict[str, Tensor],
                    generator: torch.Generator, kinds: SegmentKindsCfg | None = None) -> tuple[Scene, Tensor]:
    """Gate bars and obstacles around generated waypoints, and the ground.

    Args:
        cfg: pools, densities and ranges.
        waypoints: (N, G >= 3) from :func:`~dronerace.world.generator.generate_waypoints`.
        rel_params: its ``r``, ``psi``, ``theta``: (N, G-1) m / rad; with ``kinds`` on, also ``kind``
            (N,) and ``vertical`` (N, G).
        generator: all random draws (the fixed blueprints use their own seed).
        kinds: the segment kinds the generator drew from (None: none).

    Returns:
        The scene (P = :func:`num_prims` slots, order: gate bars of waypoints 1..G-2, trees, walls,
        orbit obstacles by :data:`ORBIT_SHAPES`, blockers of segments 0..G-3, cages, poles of
        waypoints 1..G-2, line poles of segments 0..G-3, then frames of waypoints 1..G-2), and the
        obstacle-free radius (N, G) m. Cage, pole, line-pole and frame sizes are drawn per env even
        with ``fixed_blueprints`` (a cage or frame is sized to its gate).
    """
    wp, dev = waypoints, waypoints.device
    n, g = wp.num_envs, wp.num_waypoints
    if g < 3:
        raise ValueError(f"place_obstacles needs at least 3 waypoints, got {g}")
    n_seg = g - 2
    rho = free_radius(wp, cfg.extra_clearance)
    r = rel_params["r"][:, :n_seg].to(dev)
    r_min, r_max = segment_ranges(rho[:, : n_seg + 1], r)
    q_seg = quat_mul(wp.quat_w[:, :n_seg], quat_from_euler(
        torch.zeros_like(r), -rel_params["theta"][:, :n_seg].to(dev), rel_params["psi"][:, :n_seg].to(dev)))
    x_seg = quat_rotate(q_seg, wp.pos_w.new_tensor((1.0, 0.0, 0.0)).expand(n, n_seg, 3))
    seg = _Segments(pos_w=wp.pos_w[:, :n_seg], quat_w=q_seg, x_w=x_seg, r=r, r_min=r_min, r_max=r_max)
    lo, hi = cfg.density_scale
    scale = 1.0 if lo == hi == 1.0 else uniform(generator, (n,), lo, hi, dev)
    groups = _groups(cfg, kinds)
    kind = rel_params["kind"].to(dev) if kinds is not None and any(kinds.shares()) else None
    counts = obstacle_counts(cfg, r_min, r_max, r, scale)
    # sizes: from the blueprint seed (the same in every env and call) or fresh per env
    blueprints = torch.Generator(device=generator.device).manual_seed(cfg.blueprint_seed)
    shape_lead, shape_gen = ((1,), blueprints) if cfg.fixed_blueprints else ((n,), generator)

    gate_ids = slice(1, g - 1)
    bars = shapes.gate_bars(wp.width[:, gate_ids], wp.height[:, gate_ids], cfg.gate_depth,
                            cfg.gate_bar_width, cfg.gate_bar_length)
    parts = [_scene(bars.transform(wp.pos_w[:, gate_ids], wp.quat_w[:, gate_ids]), wp.gate[:, gate_ids], Tag.GATE)]
    free = (wp.pos_w[:, : g - 1], rho[:, : g - 1])  # spheres of the waypoints 0..G-2
    if cfg.num_trees:
        origin, quat, active = _place_trees(cfg.num_trees, counts["tree"], seg, generator)
        local = shapes.tree(cfg.tree, shape_lead + (cfg.num_trees,), shape_gen, dev)
        parts.append(_scene(local.transform(origin, quat), _outside(origin, active, *free), Tag.TREE))
    if cfg.num_walls:
        origin, quat, active = _place_walls(cfg.num_walls, counts["wall"], seg, cfg.wall_dist_scale, generator)
        local = _wall_prims(cfg.sizes, shape_lead + (cfg.num_walls,), shape_gen, dev)
        parts.append(_scene(local.transform(origin, quat), _outside(origin, active, *free), Tag.WALL))
    pools = {k: v for k, v in orbit_pools(cfg).items() if v}
    if pools:
        origin, quat, active = _place_orbit(sum(pools.values()), counts["orbit"], seg, cfg.std_dev_scale, generator)
        active = _outside(origin, active, *free)
        start = 0
        for name, k in pools.items():  # a loop over shape pools, not envs
            local = _orbit_prims(name, cfg.sizes, shape_lead + (k,), shape_gen, dev)
            cols = slice(start, start + k)
            parts.append(_scene(local.transform(origin[:, cols], quat[:, cols]), active[:, cols], Tag.ORBIT))
            start += k
    if groups["blockers"] or groups["line_poles"]:
        reach = gate_reach(wp.quat_w[:, : n_seg + 1], wp.width[:, : n_seg + 1], wp.height[:, : n_seg + 1],
                           cfg, seg.x_w)
    if groups["blockers"]:
        local = _wall_prims(cfg.sizes, shape_lead + (n_seg,), shape_gen, dev)
        half = local.size[..., 0, :].expand(n, n_seg, 3)
        origin, active = _place_blockers(cfg, seg, reach, half, _share(cfg.blocker_share, kind, SegmentKind.WALLS),
                                         scale, generator)
        parts.append(_scene(local.transform(origin, seg.quat_w), active, Tag.WALL))
    if groups["cages"] or groups["poles"]:
        cage_share = _share(cfg.dressing.cage_share, kind, SegmentKind.CAGES) if groups["cages"] else None
        parts += _dress_gates(cfg, wp, cage_share, scale, generator)
    u = torch.as_tensor(scale, dtype=wp.pos_w.dtype, device=dev).reshape(-1, 1).clamp(max=1.0)  # (N or 1, 1)
    if groups["line_poles"]:
        prob = torch.where((kind == SegmentKind.LINE_POLES).unsqueeze(-1), u, 0.0).expand(n, n_seg)
        poles, active = place_line_poles(kinds.line_poles, seg.pos_w, seg.quat_w, reach[..., 0] + cfg.blocker_margin,
                                         seg.r - reach[..., 1] - cfg.blocker_margin, prob, generator)
        parts.append(_scene(poles, active, Tag.WALL))
    if groups["frames"]:
        half = gate_half_extents(wp.width, wp.height, cfg)
        boxes = keep_free_boxes(wp.pos_w, wp.quat_w, half, kinds.approach)
        floor = (kind == SegmentKind.VERTICAL).unsqueeze(-1) & rel_params["vertical"][:, gate_ids].to(dev)
        prob = (torch.where((kind == SegmentKind.FRAMES).unsqueeze(-1), u, 0.0)
                + torch.where(floor, kinds.vertical.floor_share * u, 0.0))
        frames, active = place_frames(kinds.frames, wp.pos_w[:, gate_ids], wp.quat_w[:, gate_ids], half[:, gate_ids],
                                      torch.arange(1, g - 1, device=dev), boxes, prob, generator)
        parts.append(_scene(frames, active & wp.gate[:, gate_ids], Tag.WALL))

    scene = Scene.cat(parts)
    if cfg.ground:
        z = wp.pos_w[..., 2]
        top = (z - rho).min(-1).values - uniform(generator, (n,), *cfg.ground_dist, dev)
        # a negative ground_dist may lift it; half the free radius keeps it below every gate's opening
        top = torch.minimum(top, (z - rho / 2).min(-1).values)
        scene.ground_z = top.clamp_min(cfg.ground_z_min)
    return scene, rho


def _outside(origin: Tensor, active: Tensor, centres: Tensor, radii: Tensor) -> Tensor:
    """Clear the obstacles whose origin lies in an obstacle-free sphere.

    origin: (N, M, 3) m; active: (N, M); centres: (N, K, 3) m; radii: (N, K) m. Returns (N, M) bool.
    """
    # closed balls, with a tolerance: with range_j = 0 a tree or orbit obstacle lands on a sphere up
    # to float rounding, and that rounding (which differs between CPUs) must not decide whether it stays
    dist = (origin.unsqueeze(2) - centres.unsqueeze(1)).norm(dim=-1)
    inside = (dist <= radii.unsqueeze(1) + ON_SPHERE_TOL).any(-1)
    return active & ~inside


def _place_trees(m: int, count: Tensor, seg: _Segments, gen: torch.Generator) -> tuple[Tensor, Tensor, Tensor]:
    """Tree bases on the centre lines, trunks across the path. Returns origin (N,M,3), quat (N,M,4), active (N,M)."""
    n, dev = seg.r.shape[0], seg.r.device
    rank = torch.arange(m, device=dev).expand(n, m)
    j = _segments_of(rank, count, seg.r_max - seg.r_min)
    # dist ~ U(r_min_j, r_max_j) from waypoint j; spin ~ U(0, 2 pi) about the path
    dist = uniform(gen, (n, m), _gather(seg.r_min, j), _gather(seg.r_max, j), dev)
    origin = _gather(seg.pos_w, j) + dist.unsqueeze(-1) * _gather(seg.x_w, j)
    quat = quat_mul(_gather(seg.quat_w, j), rot_x(uniform(gen, (n, m), 0.0, 2 * math.pi, dev)))
    return origin, quat, rank < count.unsqueeze(-1)


def _place_walls(m: int, count: Tensor, seg: _Segments, dist_scale: float,
                 gen: torch.Generator) -> tuple[Tensor, Tensor, Tensor]:
    """Walls across the segments, facing along them. Returns origin (N,M,3), quat (N,M,4), active (N,M)."""
    n, dev = seg.r.shape[0], seg.r.device
    rank = torch.arange(m, device=dev).expand(n, m)
    j = _segments_of(rank, count, seg.r.square())
    r = _gather(seg.r, j)
    # in the segment frame: x ~ N(r/2, (r/6)^2), y, z ~ U(-r/2, r/2) * dist_scale
    local = torch.stack((normal(gen, (n, m), 0.5 * r, r / 6.0, dev),
                         uniform(gen, (n, m), -0.5 * r, 0.5 * r, dev) * dist_scale,
                         uniform(gen, (n, m), -0.5 * r, 0.5 * r, dev) * dist_scale), -1)
    quat = _gather(seg.quat_w, j)
    return _gather(seg.pos_w, j) + quat_rotate(quat, local), quat, rank < count.unsqueeze(-1)


def _place_orbit(m: int, count: Tensor, seg: _Segments, std_scale: float,
                 gen: torch.Generator) -> tuple[Tensor, Tensor, Tensor]:
    """Obstacles on spheres around the segment starts. Returns origin (N,M,3), quat (N,M,4), active (N,M)."""
    n, dev = seg.r.shape[0], seg.r.device
    # the slots are used in a random order, so the shapes in use are a random mix
    order = torch.argsort(torch.rand((n, m), generator=gen, device=gen.device).to(dev), -1)
    rank = torch.argsort(order, -1)
    rng, mean = seg.r_max - seg.r_min, 0.5 * (seg.r_max + seg.r_min)
    j = _segments_of(rank, count, mean.square())
    # radius ~ N(mean_j, (range_j / 6 * std_scale)^2); direction uniform on the sphere
    radius = normal(gen, (n, m), _gather(mean, j), _gather(rng, j) / 6.0 * std_scale, dev).clamp_min(0.0)
    az = uniform(gen, (n, m), 0.0, 2 * math.pi, dev)
    el = torch.asin(uniform(gen, (n, m), -1.0, 1.0, dev))
    direction = torch.stack((el.cos() * az.cos(), el.cos() * az.sin(), el.sin()), -1)
    origin = _gather(seg.pos_w, j) + radius.unsqueeze(-1) * direction
    quat = quat_normalize(torch.randn((n, m, 4), generator=gen, device=gen.device).to(dev))  # uniform on SO(3)
    return origin, quat, rank < count.unsqueeze(-1)


def _place_blockers(cfg: ObstacleCfg, seg: _Segments, reach: Tensor, half: Tensor, share: float | Tensor,
                    scale: Tensor | float, gen: torch.Generator) -> tuple[Tensor, Tensor]:
    """One blocker per segment across its straight line, uniformly along the gap between the gate boxes.

    The wall faces along the segment, so its extent along the axis is its half thickness, and disjoint
    slabs on that axis (``blocker_margin`` apart) separate it from both gates.

    reach: (N, S, 2) m from :func:`gate_reach`; half: (N, S, 3) m, the wall's half extents (thickness,
    width, height); share: the probability per env (float or (N, 1)) before the density scale. Returns
    origin (N, S, 3) m, world frame, and active (N, S): drawn with probability share times the density
    scale, where the gap holds the wall.
    """
    n, s_count, dev = seg.r.shape[0], seg.r.shape[1], seg.r.device
    lo = reach[..., 0] + cfg.blocker_margin + half[..., 0]
    hi = seg.r - reach[..., 1] - cfg.blocker_margin - half[..., 0]
    x = uniform(gen, (n, s_count), lo, torch.maximum(hi, lo), dev)
    # lateral shift below the half width / height: the straight line meets the wall off its centre
    side = uniform(gen, (n, s_count, 2), -cfg.blocker_offset, cfg.blocker_offset, dev) * half[..., 1:]
    local = torch.cat((x.unsqueeze(-1), side), -1)
    share = (share * torch.as_tensor(scale, dtype=x.dtype, device=dev).reshape(-1, 1)).clamp(max=1.0)
    drawn = uniform(gen, (n, s_count), 0.0, 1.0, dev) < share
    return seg.pos_w + quat_rotate(seg.quat_w, local), drawn & (hi >= lo)


def _dress_gates(cfg: ObstacleCfg, wp: Waypoints, cage_share: float | Tensor | None, scale: Tensor | float,
                 gen: torch.Generator) -> list[Scene]:
    """Cages around, and poles behind, the gates of waypoints 1..G-2 (``cfg.dressing``; cages with
    probability ``cage_share``, a float or (N, 1), None: no cage slots).

    A cage is a wireframe centred on the gate, in its frame: ``cage_length`` along the normal and, in the
    gate plane, the gate box plus ``cage_gap`` plus the bar on each side, so every bar lies beside the
    gate box and the faces along the normal stay open. A pole is a cylinder whose axis lies in a plane
    parallel to the gate, ``pole_dist`` behind it. Either is dropped where its bounding sphere would
    meet the bounding sphere of another waypoint's gate box (so neither touches another gate).
    Returns the cage scene (if ``cage_share`` is given), then the pole scene (if ``pole_share > 0``).
    """
    d, n, g, dev = cfg.dressing, wp.num_envs, wp.num_waypoints, wp.device
    ids, lead = slice(1, g - 1), (n, g - 2)
    pos, quat = wp.pos_w[:, ids], wp.quat_w[:, ids]
    gate_r = gate_half_extents(wp.width, wp.height, cfg).norm(dim=-1)  # (N, G) bounding radius
    other = torch.ones(g - 2, g, dtype=torch.bool, device=dev)
    other[torch.arange(g - 2), torch.arange(1, g - 1)] = False  # waypoint k is not "another" gate of k
    share = torch.as_tensor(scale, dtype=pos.dtype, device=dev).reshape(-1, 1).expand(lead)

    def keep(p: float | Tensor, centre: Tensor, radius: Tensor) -> Tensor:
        """centre: (N, G-2, 3) m, radius: (N, G-2) m of the obstacles. Returns active (N, G-2)."""
        dist = (centre.unsqueeze(2) - wp.pos_w.unsqueeze(1)).norm(dim=-1)  # (N, G-2, G)
        touches = (dist <= radius.unsqueeze(-1) + gate_r.unsqueeze(1)) & other
        drawn = uniform(gen, lead, 0.0, 1.0, dev) < (p * share).clamp(max=1.0)
        return wp.gate[:, ids] & drawn & ~touches.any(-1)

    parts = []
    if cage_share is not None:
        bar = uniform(gen, lead, *d.cage_bar, dev)
        inner = (gate_half_extents(wp.width[:, ids], wp.height[:, ids], cfg)[..., 1:]
                 + uniform(gen, lead + (2,), *d.cage_gap, dev))  # (N, G-2, 2) m, half opening
        size = torch.cat((uniform(gen, lead + (1,), *d.cage_length, dev), 2.0 * (inner + bar.unsqueeze(-1))), -1)
        cage = shapes.wireframe(size, bar).transform(pos, quat)
        parts.append(_scene(cage, keep(cage_share, pos, 0.5 * size.norm(dim=-1)), Tag.WALL))
    if d.pole_share > 0:
        radius, length = uniform(gen, lead, *d.pole_radius, dev), uniform(gen, lead, *d.pole_length, dev)
        local = torch.cat((uniform(gen, lead + (1,), *d.pole_dist, dev),
                           uniform(gen, lead + (2,), -d.pole_offset, d.pole_offset, dev)), -1)
        centre = pos + quat_rotate(quat, local)
        q_pole = quat_mul(quat, rot_x(uniform(gen, lead, 0.0, math.pi, dev)))
        reach = torch.sqrt((0.5 * length) ** 2 + radius**2)
        parts.append(_scene(shapes.cylinder(radius, length).transform(centre, q_pole),
                            keep(d.pole_share, centre, reach), Tag.WALL))
    return parts


def _scene(prims: Prims, active: Tensor, tag: Tag) -> Scene:
    n = active.shape[0]
    return shapes.scene_from_prims(prims, active, torch.full_like(active, int(tag), dtype=torch.long),
                                   torch.full((n,), float("-inf"), device=active.device))
