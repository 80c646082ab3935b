"""Obstacle manager: counts, obstacle-free spheres, hidden slots, blueprints, determinism, ground."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from torch.testing import assert_close

from dronerace.cfg import update
from dronerace.sim.frames import quat_rotate
from dronerace.world.config import ObstacleCfg, OrbitPoolCfg, ShapeSizeCfg, WaypointGenCfg, WorldCfg
from dronerace.world.generator import generate_waypoints
from dronerace.world.obstacles import num_prims, obstacle_counts, place_obstacles, segment_ranges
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
    inside = (dist < rho[:, None, :3] - 1e-4).any(-1)  # float noise on the sphere surface aside
    assert not (inside & active).any()
    assert (inside & ~active).any()  # the test exercises the clearing, it is not vacuous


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
