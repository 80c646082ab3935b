"""Obstacle manager: counts, obstacle-free spheres, hidden slots, blueprints, determinism, ground, blockers,
cages and poles."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from torch.testing import assert_close

from dronerace.cfg import update
from dronerace.errors import ConfigError
from dronerace.sim.frames import quat_conj, quat_rotate
from dronerace.world.config import GateDressingCfg, ObstacleCfg, OrbitPoolCfg, ShapeSizeCfg, WaypointGenCfg, WorldCfg
from dronerace.world.gate_box import gate_half_extents
from dronerace.world.generator import generate_waypoints
from dronerace.world.obstacles import (
    ON_SPHERE_TOL,
    _outside,
    num_prims,
    obstacle_counts,
    place_obstacles,
    segment_ranges,
)
from dronerace.world.scene import Kind, Tag
from dronerace.world.waypoints import Waypoints

DIAG = math.sqrt(2 * 1.5**2)  # 1.5 m square waypoints
RHO = DIAG + 1.4
BAR_WIDTH = ObstacleCfg().gate_bar_width


def _line_track(n: int = 2) -> tuple[Waypoints, dict]:
    """4 waypoints on the x-axis at 0, 10, 18 and 26 m, 1.5 m square, facing +x; flown: 0 -> 1 -> 2."""
    quat = torch.zeros(n, 4, 4)
    quat[..., 0] = 1.0
    pos = torch.tensor([[0.0, 0, 20], [10, 0, 20], [18, 0, 20], [26, 0, 20]]).expand(n, 4, 3).clone()
    wp = Waypoints(pos_w=pos, quat_w=quat, width=torch.full((n, 4), 1.5), height=torch.full((n, 4), 1.5),
                   gate=torch.tensor([[False, True, False, False]]).expand(n, 4).clone())
    z = torch.zeros(n, 3)
    return wp, {"r": torch.tensor([[10.0, 8.0, 8.0]]).expand(n, 3), "psi": z, "theta": z}


def test_counts_hand_computed():
    cfg = ObstacleCfg(num_trees=10, num_walls=12, num_orbit=OrbitPoolCfg(box=10), orbit_density=0.01)
    rho = torch.full((1, 3), RHO)
    r = torch.tensor([[10.0, 8.0]])
    r_min, r_max = segment_ranges(rho, r)
    assert_close(r_max, torch.tensor([[10 - RHO, 8 - RHO]]))
    counts = obstacle_counts(cfg, r_min, r_max, r)
    # trees: ceil((10 - 2 rho) + (8 - 2 rho)) = ceil(3.915) = 4
    assert counts["tree"].item() == 4
    # walls: ceil(10^2 + 8^2) = 164, clamped to the pool of 12
    assert counts["wall"].item() == 12
    # orbit: means (5, 4) -> ceil(4 pi * 41 * 0.01) = ceil(5.152) = 6
    assert counts["orbit"].item() == 6


def _trunk_bases(scene, start: int, num: int) -> torch.Tensor:
    idx = torch.arange(num) * 13 + start
    axis = quat_rotate(scene.quat_w[:, idx], torch.tensor([0.0, 0, 1]).expand(scene.pos_w[:, idx].shape))
    return scene.pos_w[:, idx] - axis * scene.size[:, idx, 1:2]


def test_trees_split_between_segments_on_the_centre_line():
    wp, params = _line_track()
    cfg = ObstacleCfg(num_trees=10, num_walls=0)
    scene, rho = place_obstacles(cfg, wp, params, torch.Generator().manual_seed(0))
    assert_close(rho, torch.full((2, 4), RHO))
    trees = scene.tag == Tag.TREE
    active_trees = scene.active[trees].reshape(2, 10, 13)[..., 0]
    assert active_trees[:, :4].all() and not active_trees[:, 4:].any()
    base = _trunk_bases(scene, 8, 10)[:, :4]  # after the bars of waypoints 1 and 2
    assert_close(base[..., 1:], torch.tensor([0.0, 20.0]).expand(2, 4, 2), atol=1e-4, rtol=0)
    # split in proportion to the free ranges (2.96, 0.96): round(4 * 0.755) = 3 trees on segment 0
    x = base[..., 0]
    assert ((x[:, :3] >= RHO) & (x[:, :3] <= 10 - RHO)).all()
    assert ((x[:, 3] >= 10 + RHO) & (x[:, 3] <= 18 - RHO)).all()


def _origins(scene, cfg: ObstacleCfg, g: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Origin and active flag of every managed obstacle (trees by trunk base, others by centroid)."""
    start = 4 * (g - 2)
    origins = [_trunk_bases(scene, start, cfg.num_trees)]
    active = [scene.active[:, start : start + 13 * cfg.num_trees : 13]]
    i = start + 13 * cfg.num_trees
    per = [(cfg.num_walls, 1)] + [(getattr(cfg.num_orbit, s), k) for s, k in
                                  (("box", 1), ("capsule", 1), ("wireframe", 12), ("cylinder", 1),
                                   ("hollow_cuboid", 4), ("sphere", 1))]
    for count, k in per:
        block = scene.pos_w[:, i : i + count * k].reshape(scene.num_envs, count, k, 3)
        origins.append(block.mean(2))
        active.append(scene.active[:, i : i + count * k : k])
        i += count * k
    assert i == scene.num_prims
    return torch.cat(origins, 1), torch.cat(active, 1)


@pytest.mark.parametrize("level_like", [False, True])
def test_no_active_obstacle_origin_in_free_spheres(level_like):
    pools = OrbitPoolCfg(2, 2, 2, 2, 2, 2)
    cfg = ObstacleCfg(num_trees=6, num_walls=12, num_orbit=pools, orbit_density=1.0,
                      extra_clearance=1.0 if level_like else 1.4)
    gen = torch.Generator().manual_seed(3)
    wp, params = generate_waypoints(WaypointGenCfg(), 64, gen, "cpu", gate_bar_width=BAR_WIDTH)
    scene, rho = place_obstacles(cfg, wp, params, gen)
    assert scene.num_prims == num_prims(cfg, 4)
    origin, active = _origins(scene, cfg, 4)
    dist = (origin.unsqueeze(2) - wp.pos_w[:, None, :3]).norm(dim=-1)  # spheres of waypoints 0, 1, 2
    inside = (dist <= rho[:, None, :3] + ON_SPHERE_TOL).any(-1)  # closed balls, on-sphere included
    assert not (inside & active).any()
    assert (inside & ~active).any()  # the test exercises the clearing, it is not vacuous


def test_origin_on_a_free_sphere_is_cleared_whatever_the_rounding():
    """An obstacle placed at exactly the free radius (range_j = 0) lands a few ulp inside or outside
    the sphere in float32, far from the origin; it is cleared either way, and 1 mm out it stays."""
    centre = torch.tensor([[[97.3, -51.7, 23.9]]])  # (N=1, K=1, 3) m: coordinates whose ulp is ~8e-6 m
    radius = torch.tensor([[3.38]])
    az = torch.linspace(0.0, 2 * math.pi, 512)
    direction = torch.stack((az.cos() * 0.6, az.sin() * 0.6, torch.full_like(az, 0.8)), -1)
    on = centre + radius.unsqueeze(-1) * direction.unsqueeze(0)  # (1, 512, 3)
    gap = (on - centre).norm(dim=-1) - radius
    assert (gap > 0).any() and (gap < 0).any()  # rounding puts some outside, some inside the sphere
    active = torch.ones(1, 512, dtype=torch.bool)
    assert not _outside(on, active, centre, radius).any()
    off = centre + (radius + 1e-3).unsqueeze(-1) * direction.unsqueeze(0)
    assert _outside(off, active, centre, radius).all()


def test_hidden_slots_are_inactive_and_gate_bars_follow_flags():
    gen = torch.Generator().manual_seed(0)
    wp, params = generate_waypoints(WaypointGenCfg(), 16, gen, "cpu", gate_bar_width=BAR_WIDTH)
    cfg = ObstacleCfg(num_trees=3, tree_density=0.0, num_walls=5, wall_density=0.0,
                      num_orbit=OrbitPoolCfg(sphere=4), orbit_density=0.0, ground=False)
    scene, _ = place_obstacles(cfg, wp, params, gen)
    assert not scene.active[scene.tag != Tag.GATE].any()
    bars = scene.active[:, :8].reshape(16, 2, 4)
    assert torch.equal(bars, wp.gate[:, 1:3, None].expand(16, 2, 4))
    assert torch.isinf(scene.ground_z).all()


def _sizes(cfg: ObstacleCfg, seed: int):
    gen = torch.Generator().manual_seed(seed)
    wp, params = generate_waypoints(WaypointGenCfg(), 4, gen, "cpu", gate_bar_width=BAR_WIDTH)
    scene, _ = place_obstacles(cfg, wp, params, gen)
    return scene.size[:, 8:], scene.pos_w[:, 8:]


def test_fixed_blueprints_keep_shapes_default_resamples():
    cfg = ObstacleCfg(num_trees=2, num_walls=3, num_orbit=OrbitPoolCfg(box=2, wireframe=1))
    fixed = dataclasses.replace(cfg, fixed_blueprints=True)
    (s1, p1), (s2, p2) = _sizes(fixed, 1), _sizes(fixed, 2)
    walls = slice(26, 29)
    assert_close(s1, s2)  # same shapes and sizes in every call ...
    assert_close(s1, s1[:1].expand_as(s1))  # ... and in every env
    assert not torch.allclose(p1, p2)  # while the poses change
    d1, d2 = _sizes(cfg, 1)[0], _sizes(cfg, 2)[0]
    assert not torch.allclose(d1[:, walls], d2[:, walls])
    assert not torch.allclose(d1[0, walls], d1[1, walls])


def test_deterministic_and_sizes_in_range():
    cfg = ObstacleCfg(num_orbit=OrbitPoolCfg(box=3, sphere=3), orbit_density=1.0)
    a, b = _sizes(cfg, 9), _sizes(cfg, 9)
    assert torch.equal(a[0], b[0]) and torch.equal(a[1], b[1])
    walls = a[0][:, 52:64] * 2  # full sizes of the 12 walls
    lo, hi = torch.tensor(cfg.sizes.wall_lo), torch.tensor(cfg.sizes.wall_hi)
    assert ((walls >= lo - 1e-6) & (walls <= hi + 1e-6)).all()


def test_ground_below_lowest_free_sphere():
    gen = torch.Generator().manual_seed(4)
    wp, params = generate_waypoints(WaypointGenCfg(), 128, gen, "cpu", gate_bar_width=BAR_WIDTH)
    scene, rho = place_obstacles(ObstacleCfg(), wp, params, gen)
    low = (wp.pos_w[..., 2] - rho).min(-1).values
    gap = low - scene.ground_z
    assert ((gap >= 2.0 - 1e-5) | (scene.ground_z == -20.0)).all() and (gap <= 5.0 + 1e-5).all()


def test_ground_closer_than_free_radius_stays_below_half_of_it():
    gen = torch.Generator().manual_seed(4)
    wp, params = generate_waypoints(WaypointGenCfg(), 128, gen, "cpu", gate_bar_width=BAR_WIDTH)
    scene, rho = place_obstacles(ObstacleCfg(ground_dist=(-1.0, -1.0)), wp, params, gen)
    z = wp.pos_w[..., 2]
    # top = min(z - rho) + 1, capped at min(z - rho / 2): hand-computed per env
    want = torch.minimum((z - rho).min(-1).values + 1.0, (z - rho / 2).min(-1).values).clamp_min(-20.0)
    assert_close(scene.ground_z, want)
    assert (scene.ground_z > (z - rho).min(-1).values).any()  # some ground lifted above the old floor


def test_ground_dist_below_range_is_refused():
    with pytest.raises(ConfigError, match="ground_dist"):
        ObstacleCfg(ground_dist=(-11.0, 0.0))


def test_gate_bars_sit_around_waypoint():
    wp, params = _line_track(1)
    scene, _ = place_obstacles(ObstacleCfg(num_trees=0, num_walls=0), wp, params, torch.Generator())
    assert scene.kind[0, :8].tolist() == [Kind.BOX] * 8 and scene.active[0, :4].all()
    assert_close(scene.pos_w[0, :4], torch.tensor([[10, 0, 20 + 0.8625], [10, 0, 20 - 0.8625],
                                                  [10, 0.8625, 20], [10, -0.8625, 20]]))
    assert not scene.active[0, 4:].any()  # waypoint 2 has no gate flag


def test_too_few_waypoints_is_an_error():
    wp, params = generate_waypoints(WaypointGenCfg(num_waypoints=2, anchor_id=0), 2, torch.Generator(), "cpu", gate_bar_width=BAR_WIDTH)
    with pytest.raises(ValueError, match="at least 3 waypoints"):
        place_obstacles(ObstacleCfg(), wp, params, torch.Generator())


def test_bad_ranges_are_config_errors():
    from dronerace.errors import ConfigError

    with pytest.raises(ConfigError, match=r"ShapeSizeCfg: box: lower bound 2 exceeds upper bound 0\.3"):
        ShapeSizeCfg(box=(2.0, 0.3))
    with pytest.raises(ConfigError, match=r"ShapeSizeCfg: wall_lo\[1\] / wall_hi\[1\]: lower bound 3 exceeds"):
        ShapeSizeCfg(wall_lo=(0.2, 3.0, 1.5))
    with pytest.raises(ConfigError, match=r"x\.yaml: obstacles\.sizes\.box: lower bound 2 exceeds"):
        update(WorldCfg(), {"obstacles": {"sizes": {"box": [2.0, 0.3]}}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"x\.yaml: obstacles\.tree\.trunk_radius: lower bound 0\.3 exceeds"):
        update(WorldCfg(), {"obstacles": {"tree": {"trunk_radius": [0.3, 0.2]}}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"ObstacleCfg: gate_bar_width: 0\.0 is out of range \[0\.01, 2\]"):
        ObstacleCfg(gate_bar_width=0.0)


def test_density_scale_spreads_clutter_per_env():
    """(0, 0) leaves only the gate bars; (1, 1) is the unscaled default, draw for draw; a spread
    gives the envs different counts, about half the unscaled ones on average."""
    n = 64
    wp, params = _line_track(n)
    cfg = ObstacleCfg(num_trees=10, num_walls=12, num_orbit=OrbitPoolCfg(box=10), orbit_density=0.01)

    def scene_of(c: ObstacleCfg):
        return place_obstacles(c, wp, params, torch.Generator().manual_seed(5))[0]

    empty = scene_of(dataclasses.replace(cfg, density_scale=(0.0, 0.0)))
    assert not (empty.active & (empty.tag != int(Tag.GATE))).any()
    assert (empty.active & (empty.tag == int(Tag.GATE))).any()
    default, unit = scene_of(cfg), scene_of(dataclasses.replace(cfg, density_scale=(1.0, 1.0)))
    assert torch.equal(default.active, unit.active) and torch.equal(default.pos_w, unit.pos_w)
    spread = scene_of(dataclasses.replace(cfg, density_scale=(0.0, 1.0)))
    per_env = (spread.active & (spread.tag != int(Tag.GATE))).sum(-1)
    assert per_env.unique().numel() > 3
    full = (default.active & (default.tag != int(Tag.GATE))).sum(-1)
    assert per_env.float().mean() < 0.75 * full.float().mean()  # E[u] = 0.5


def test_density_scale_range_must_be_ordered():
    from dronerace.errors import ConfigError

    with pytest.raises(ConfigError, match="ObstacleCfg: density_scale: lower bound 0.8 exceeds"):
        ObstacleCfg(density_scale=(0.8, 0.2))


def _box_corners(scene, env: torch.Tensor, slot: torch.Tensor) -> torch.Tensor:
    """(K, 8, 3) world corners of box slots (env, slot) (K,)."""
    signs = torch.tensor([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=torch.float32)
    half = scene.size[env, slot].unsqueeze(1) * signs
    q = scene.quat_w[env, slot].unsqueeze(1).expand(-1, 8, 4)
    return scene.pos_w[env, slot].unsqueeze(1) + quat_rotate(q, half)


def test_blocker_on_a_straight_line_hand_computed():
    """Gates facing along the line: each gate box reaches 0.075 m (half depth) along it, so a 0.2 m wall
    (wall_lo/hi thickness) centre lies in [0.075 + 0.5 + 0.1, r - 0.675] from the segment start, faces
    along x, and its centre is off the line by less than 0.8 of its half width / height."""
    n = 256
    wp, params = _line_track(n)
    cfg = ObstacleCfg(num_trees=0, num_walls=0, blocker_share=1.0)
    scene, _ = place_obstacles(cfg, wp, params, torch.Generator().manual_seed(0))
    assert scene.num_prims == num_prims(cfg, 4) == num_prims(ObstacleCfg(num_trees=0, num_walls=0), 4) + 2
    blk = slice(8, 10)  # after the 8 gate-bar slots of waypoints 1-2
    assert scene.active[:, blk].all() and (scene.tag[:, blk] == int(Tag.WALL)).all()
    pos, half = scene.pos_w[:, blk], scene.size[:, blk]
    starts, lengths = torch.tensor([0.0, 10.0]), torch.tensor([10.0, 8.0])
    x = pos[..., 0] - starts
    assert (x >= 0.675 - 1e-5).all() and (x <= lengths - 0.675 + 1e-5).all()
    assert x.std() > 1.0  # spread along the gap, not pinned
    assert (pos[..., 1].abs() <= 0.8 * half[..., 1] + 1e-6).all()
    assert ((pos[..., 2] - 20).abs() <= 0.8 * half[..., 2] + 1e-6).all()
    assert_close(scene.quat_w[:, blk], torch.tensor([1.0, 0, 0, 0]).expand(n, 2, 4))


def test_blockers_clear_both_gates_and_cut_the_straight_line():
    """Property on level-4 style worlds with close legs and small gates: every active blocker is separated
    from the bars of both its gates along the segment axis by the margin, and the straight segment between
    the waypoint centres passes through it."""
    gen_cfg = WaypointGenCfg(num_waypoints=6, r_range=(3.0, 18.0), size_range=(1.0, 2.0), gate_flag=1,
                             psi_range=(-1.0, 1.0), theta_range=(-0.4, 0.4), gamma_range=(0.0, 0.3))
    n = 200
    wp, params = generate_waypoints(gen_cfg, n, torch.Generator().manual_seed(3), "cpu", gate_bar_width=BAR_WIDTH)
    cfg = ObstacleCfg(num_trees=0, num_walls=0, blocker_share=1.0, extra_clearance=0.0)
    scene, _ = place_obstacles(cfg, wp, params, torch.Generator().manual_seed(4))
    n_seg, bars = 4, 4 * 4  # 4 flown segments; 4 bars on each of waypoints 1..4
    active = scene.active[:, bars:]
    assert active.float().mean() > 0.8  # most legs hold one
    env, seg = active.nonzero(as_tuple=True)
    wall = _box_corners(scene, env, bars + seg)  # (K, 8, 3)
    a, b = wp.pos_w[env, seg], wp.pos_w[env, seg + 1]
    axis = (b - a) / (b - a).norm(dim=-1, keepdim=True)
    proj = lambda pts: ((pts - a.unsqueeze(1)) * axis.unsqueeze(1)).sum(-1)  # noqa: E731
    w_lo, w_hi = proj(wall).min(-1).values, proj(wall).max(-1).values
    for end, side in ((seg, "start"), (seg + 1, "end")):
        has_bars = (end >= 1) & (end <= n_seg)
        k = has_bars.nonzero().squeeze(1)
        slots = (4 * (end[k] - 1)).unsqueeze(1) + torch.arange(4)
        corners = _box_corners(scene, env[k].repeat_interleave(4), slots.reshape(-1)).reshape(k.numel(), 32, 3)
        p = ((corners - a[k].unsqueeze(1)) * axis[k].unsqueeze(1)).sum(-1)
        gap = w_lo[k] - p.max(-1).values if side == "start" else p.min(-1).values - w_hi[k]
        assert (gap >= cfg.blocker_margin - 1e-4).all(), side
    # the centre line meets the wall: in the wall frame the segment crosses x = 0 inside |y|, |z| < half
    q_inv = scene.quat_w[env, bars + seg] * torch.tensor([1.0, -1, -1, -1])
    a_l, b_l = quat_rotate(q_inv, a - scene.pos_w[env, bars + seg]), quat_rotate(q_inv, b - scene.pos_w[env, bars + seg])
    t = a_l[:, 0] / (a_l[:, 0] - b_l[:, 0])
    cross = a_l + t.unsqueeze(-1) * (b_l - a_l)
    half = scene.size[env, bars + seg]
    assert ((t > 0) & (t < 1)).all()
    assert (cross[:, 1].abs() < half[:, 1]).all() and (cross[:, 2].abs() < half[:, 2]).all()


def test_blocker_share_and_density_scale():
    n = 400
    wp, params = _line_track(n)
    base = ObstacleCfg(num_trees=0, num_walls=0, blocker_share=0.5)

    def blockers(c: ObstacleCfg) -> torch.Tensor:
        return place_obstacles(c, wp, params, torch.Generator().manual_seed(1))[0].active[:, 8:]

    assert abs(blockers(base).float().mean().item() - 0.5) < 0.05
    assert not blockers(dataclasses.replace(base, density_scale=(0.0, 0.0))).any()
    assert blockers(dataclasses.replace(base, blocker_share=1.0, density_scale=(2.0, 2.0))).all()


def test_blocker_fields_are_checked():
    with pytest.raises(ConfigError, match=r"x\.yaml: obstacles\.blocker_share: 1\.5 is out of range \[0, 1\]"):
        update(WorldCfg(), {"obstacles": {"blocker_share": 1.5}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"blocker_offset: -0\.1 is out of range"):
        ObstacleCfg(blocker_offset=-0.1)


BARE = ObstacleCfg(num_trees=0, num_walls=0)
FIXED = GateDressingCfg(cage_share=1.0, cage_gap=(0.5, 0.5), cage_length=(3.0, 3.0), cage_bar=(0.4, 0.4),
                        pole_share=1.0, pole_dist=(2.0, 2.0), pole_offset=0.0, pole_radius=(0.2, 0.2),
                        pole_length=(3.0, 3.0))
CAGES, POLES = slice(8, 32), slice(32, 34)  # after the 8 gate-bar slots of waypoints 1-2 (line track)


def test_cage_and_pole_hand_computed():
    """Line track, a 1.5 m gate at waypoint 1 = (10, 0, 20) facing +x: its box reaches max(0.75 + 0.225, 1.0)
    = 1.0 m in the plane, so with a 0.5 m gap and 0.4 m bars the cage is 3.0 x 3.8 x 3.8 m and its bars
    along x run at y, z = ±(1.9 - 0.2) = ±1.7 m; the pole's centre is 2 m behind the gate on its axis.
    Waypoint 2 has no gate: no cage, no pole."""
    wp, params = _line_track(3)
    cfg = dataclasses.replace(BARE, dressing=FIXED)
    scene, _ = place_obstacles(cfg, wp, params, torch.Generator().manual_seed(0))
    assert scene.num_prims == num_prims(cfg, 4) == num_prims(BARE, 4) + 2 * 12 + 2
    assert scene.active[:, 8:20].all() and not scene.active[:, 20:32].any()
    assert scene.active[:, 32].all() and not scene.active[:, 33].any()
    assert (scene.tag[:, CAGES] == int(Tag.WALL)).all() and (scene.tag[:, POLES] == int(Tag.WALL)).all()
    along_x = scene.pos_w[0, 8:12]  # wireframe order: the 4 bars along x first
    assert_close(along_x[:, 0], torch.full((4,), 10.0))
    assert_close(along_x[:, 1].abs(), torch.full((4,), 1.7))
    assert_close((along_x[:, 2] - 20.0).abs(), torch.full((4,), 1.7), atol=1e-5, rtol=0)
    assert_close(scene.size[0, 8], torch.tensor([1.5, 0.2, 0.2]))
    assert_close(scene.pos_w[:, 32], torch.tensor([12.0, 0.0, 20.0]).expand(3, 3))
    assert_close(scene.size[:, 32], torch.tensor([0.2, 1.5, 0.0]).expand(3, 3))
    axis = quat_rotate(scene.quat_w[:, 32], torch.tensor([0.0, 0.0, 1.0]).expand(3, 3))
    assert_close(axis[:, 0], torch.zeros(3), atol=1e-6, rtol=0)  # the pole lies parallel to the gate


def test_dressing_clears_other_gates_and_leaves_the_gate_open():
    """Property on level-4 style worlds: every active cage and pole keeps its bounding sphere off the
    bounding sphere of every other waypoint's gate box, and every cage bar lies beside its gate's box in
    the gate plane (|y| or |z| beyond it), so the gate and its straight passage stay free."""
    gen_cfg = WaypointGenCfg(num_waypoints=6, r_range=(3.0, 18.0), size_range=(1.0, 2.0), gate_flag=1,
                             psi_range=(-1.0, 1.0), theta_range=(-0.4, 0.4), gamma_range=(0.0, 0.3))
    n, g = 200, 6
    wp, params = generate_waypoints(gen_cfg, n, torch.Generator().manual_seed(3), "cpu",
                                    gate_bar_width=BARE.gate_bar_width)
    cfg = dataclasses.replace(BARE, extra_clearance=0.0, dressing=GateDressingCfg(cage_share=1.0, pole_share=1.0))
    scene, _ = place_obstacles(cfg, wp, params, torch.Generator().manual_seed(4))
    bars, n_gate = 4 * (g - 2), g - 2
    cage = slice(bars, bars + 12 * n_gate)
    pole = slice(cage.stop, cage.stop + n_gate)
    assert scene.num_prims == pole.stop
    cage_on = scene.active[:, cage].reshape(n, n_gate, 12)[..., 0]
    pole_on = scene.active[:, pole]
    assert 0.3 < cage_on.float().mean() < 1.0 and 0.3 < pole_on.float().mean() < 1.0  # most, not all
    gate_half = gate_half_extents(wp.width, wp.height, cfg)  # (N, G, 3)
    gate_r = gate_half.norm(dim=-1)
    # cages: the wireframe's bounding radius is the norm of its outer half extents
    c_pos = scene.pos_w[:, cage].reshape(n, n_gate, 12, 3)
    c_half = scene.size[:, cage].reshape(n, n_gate, 12, 3)
    for k in range(n_gate):
        q = wp.quat_w[:, k + 1].unsqueeze(1).expand(n, 12, 4)
        local = quat_rotate(quat_conj(q), c_pos[:, k] - wp.pos_w[:, k + 1].unsqueeze(1))  # gate frame
        # bar k of the wireframe in the gate frame: axis-aligned there, half extents c_half
        beside = ((local[..., 1].abs() - c_half[:, k, :, 1] >= gate_half[:, k + 1, 1:2] - 1e-4)
                  | (local[..., 2].abs() - c_half[:, k, :, 2] >= gate_half[:, k + 1, 2:3] - 1e-4))
        assert beside[cage_on[:, k]].all()
        outer = (local.abs() + c_half[:, k]).amax(1)  # (N, 3) the cage's half extents
        for centre, radius, on in ((wp.pos_w[:, k + 1], outer.norm(dim=-1), cage_on[:, k]),
                                   (scene.pos_w[:, pole.start + k], scene.size[:, pole.start + k, :2].norm(dim=-1),
                                    pole_on[:, k])):
            others = [j for j in range(g) if j != k + 1]
            dist = (centre.unsqueeze(1) - wp.pos_w[:, others]).norm(dim=-1)
            assert (dist > radius.unsqueeze(1) + gate_r[:, others] - 1e-4)[on].all()


def test_dressing_share_density_scale_and_default_off():
    n = 400
    wp, params = _line_track(n)
    half = dataclasses.replace(FIXED, cage_share=0.5, pole_share=0.5)

    def on(c: ObstacleCfg) -> tuple[torch.Tensor, torch.Tensor]:
        scene = place_obstacles(c, wp, params, torch.Generator().manual_seed(1))[0]
        return scene.active[:, 8], scene.active[:, 32]

    for got in on(dataclasses.replace(BARE, dressing=half)):
        assert abs(got.float().mean().item() - 0.5) < 0.06
    assert not any(x.any() for x in on(dataclasses.replace(BARE, dressing=half, density_scale=(0.0, 0.0))))
    assert all(x.all() for x in on(dataclasses.replace(BARE, dressing=half, density_scale=(2.0, 2.0))))
    # off by default: no slots, and the draws of everything else are untouched
    assert num_prims(ObstacleCfg(), 4) == num_prims(dataclasses.replace(ObstacleCfg(), dressing=GateDressingCfg()), 4)
    only_pole = dataclasses.replace(FIXED, cage_share=0.0)
    assert num_prims(dataclasses.replace(BARE, dressing=only_pole), 4) == num_prims(BARE, 4) + 2


def test_dressing_fields_are_checked():
    with pytest.raises(ConfigError, match=r"x\.yaml: obstacles\.dressing\.cage_share: 1\.5 is out of range \[0, 1\]"):
        update(WorldCfg(), {"obstacles": {"dressing": {"cage_share": 1.5}}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"x\.yaml: obstacles\.dressing\.pole_dist: lower bound 3 exceeds upper "
                                          r"bound 2"):
        update(WorldCfg(), {"obstacles": {"dressing": {"pole_dist": [3.0, 2.0]}}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"obstacles\.dressing\.colour"):
        update(WorldCfg(), {"obstacles": {"dressing": {"colour": 1}}}, "x.yaml")
