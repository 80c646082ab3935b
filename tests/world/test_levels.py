"""Difficulty levels: the presets match the paper's table; random worlds are consistent."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from dronerace.cfg import update
from dronerace.errors import ConfigError, DroneraceError
from dronerace.world.config import WaypointGenCfg, WorldCfg
from dronerace.world.levels import LEVELS, load_level, random_world
from dronerace.world.obstacles import num_prims
from dronerace.world.scene import Tag

# paper level: (trees, walls, orbit per shape, gate flag, extra clearance, wall dist scale, psi, theta, gamma, roll/pitch)
TABLE = {
    1: (4, 12, 0, -1, 1.4, 0.67, 0.3, 0.3, 0.2, 0.2),
    2: (8, 24, 0, 1, 1.0, 1.0, 0.3, 0.3, 0.2, 0.2),
    3: (8, 24, 10, 1, 1.0, 1.0, 0.3, 0.3, 0.2, 0.2),
    4: (8, 24, 10, 1, 1.0, 1.0, 1.0, 0.4, 0.3, 0.3),
}


@pytest.mark.parametrize("level", LEVELS)
def test_level_presets_match_the_paper(level):
    cfg = load_level(level)
    trees, walls, orbit, gate, clearance, wall_scale, psi, theta, gamma, rp = TABLE[level]
    o, g = cfg.obstacles, cfg.generator
    assert (o.num_trees, o.num_walls, o.extra_clearance, o.wall_dist_scale) == (trees, walls, clearance, wall_scale)
    assert set(dataclasses.asdict(o.num_orbit).values()) == {orbit}
    assert o.orbit_density == (1.0 if orbit else 0.0)
    assert (o.tree_density, o.wall_density, o.ground_dist) == (1.0, 1.0, (2.0, 5.0))
    assert g.gate_flag == gate and g.num_waypoints == 4
    assert (g.psi_range, g.theta_range, g.gamma_range) == ((-psi, psi), (-theta, theta), (0.0, gamma))
    assert g.init_roll_range == g.init_pitch_range == (-rp, rp)
    assert (g.r_range, g.size_range) == ((6.0, 18.0), (1.4, 2.0))


def test_level1_is_the_training_default():
    assert load_level(1).generator == WorldCfg().generator
    assert load_level(1).obstacles == WorldCfg().obstacles


@pytest.mark.parametrize("bad", [0, 5, -1])
def test_unknown_level(bad):
    with pytest.raises(DroneraceError, match="unknown difficulty level .*choose one of 1, 2, 3, 4"):
        load_level(bad)


def test_random_world_consistency(device):
    cfg = load_level(3)
    world = random_world(cfg, 3, torch.Generator().manual_seed(0), device)
    assert world.scene.num_prims == num_prims(cfg.obstacles, 4)
    assert world.obstacle_free_radius.shape == (3, 4)
    assert not world.waypoints.gate[:, [0, 3]].any()  # bars only on waypoints 1 and 2
    bars = world.scene.active[:, :8].reshape(3, 2, 4)
    assert torch.equal(bars, world.waypoints.gate[:, 1:3, None].expand(3, 2, 4))
    assert (world.scene.tag[:, :8] == Tag.GATE).all()
    assert torch.equal(world.bounds_lo_w[0].cpu(), torch.tensor([-20.0, -20.0, -40.0]))


def test_bounds_margin_closes_the_horizontal_walls_around_the_track():
    cfg = dataclasses.replace(load_level(1), bounds_margin=(3.0, 3.0), bounds_lo=(-120.0, -25.0, -60.0),
                              bounds_hi=(120.0, 120.0, 100.0))
    world = random_world(cfg, 64, torch.Generator().manual_seed(0), "cpu")
    xy = world.waypoints.pos_w[..., :2]
    # hand-computed: 3 m beyond the outermost waypoints, inside the fixed walls; z keeps them
    want_lo = torch.maximum(xy.min(1).values - 3.0, torch.tensor([-120.0, -25.0]))
    assert torch.equal(world.bounds_lo_w[:, :2], want_lo)
    assert torch.equal(world.bounds_hi_w[:, :2], torch.minimum(xy.max(1).values + 3.0, torch.tensor(120.0)))
    assert (world.bounds_lo_w[:, 2] == -60.0).all() and (world.bounds_hi_w[:, 2] == 100.0).all()
    assert (world.bounds_lo_w[:, 1] == -25.0).any()  # the fixed wall wins where it is nearer


def test_bounds_margin_off_draws_nothing():
    from dronerace.world.generator import generate_waypoints
    from dronerace.world.obstacles import place_obstacles

    cfg = load_level(1)
    a, b = torch.Generator().manual_seed(5), torch.Generator().manual_seed(5)
    random_world(cfg, 8, a, "cpu")
    wp, params = generate_waypoints(cfg.generator, 8, b, "cpu", gate_bar_width=cfg.obstacles.gate_bar_width)
    place_obstacles(cfg.obstacles, wp, params, b)
    assert torch.equal(a.get_state(), b.get_state())


def test_world_assign_leaves_other_envs_untouched():
    world = random_world(load_level(2), 4, torch.Generator().manual_seed(0), "cpu")
    new = random_world(load_level(2), 2, torch.Generator().manual_seed(1), "cpu")
    before = world.select(torch.tensor([0, 2]))
    world.assign(torch.tensor([1, 3]), new)
    assert torch.equal(world.scene.pos_w[[1, 3]], new.scene.pos_w)
    assert torch.equal(world.waypoints.pos_w[[1, 3]], new.waypoints.pos_w)
    assert torch.equal(world.scene.pos_w[[0, 2]], before.scene.pos_w)
    assert torch.equal(world.obstacle_free_radius[[0, 2]], before.obstacle_free_radius)


def test_bad_world_cfg_is_rejected_when_built():
    with pytest.raises(ConfigError, match=r"WorldCfg: bounds_lo\[2\]: 50 must be below bounds_hi\[2\] \(40\)"):
        WorldCfg(bounds_lo=(-20.0, -20.0, 50.0))
    with pytest.raises(ConfigError, match="WorldCfg: generator.num_waypoints: 2 is too few for obstacles"):
        WorldCfg(generator=WaypointGenCfg(num_waypoints=2, anchor_id=0))
    with pytest.raises(ConfigError, match=r"x\.yaml: bounds_margin"):
        update(WorldCfg(), {"bounds_margin": [8.0, 3.0]}, "x.yaml")
    with pytest.raises(ConfigError, match=r"bounds_margin\[0\]: -1\.0 is out of range"):
        update(WorldCfg(), {"bounds_margin": [-1.0, 3.0]}, "x.yaml")
    with pytest.raises(ConfigError, match=r"x\.yaml: generator\.num_waypoints: 2 is too few"):
        update(WorldCfg(), {"generator": {"num_waypoints": 2, "anchor_id": 0}}, "x.yaml")


def test_preset_typos_and_ranges_are_rejected():
    from dronerace.cfg import update

    with pytest.raises(ConfigError, match=r"x\.yaml: obstacles\.num_tres: unknown field; did you mean 'num_trees'"):
        update(WorldCfg(), {"obstacles": {"num_tres": 3}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"generator\.psi_range\[1\]: 4\.0 is out of range"):
        update(WorldCfg(), {"generator": {"psi_range": [-0.3, 4.0]}}, "x.yaml")
    with pytest.raises(ConfigError, match=r"generator\.gate_flag: 2 is not one of -1, 0, 1"):
        update(WorldCfg(), {"generator": {"gate_flag": 2}}, "x.yaml")


def test_assign_rejects_a_different_scene_size():
    a = random_world(load_level(1), 1, torch.Generator(), "cpu")
    b = random_world(load_level(2), 1, torch.Generator(), "cpu")
    with pytest.raises(ValueError, match="primitives"):
        a.assign(torch.tensor([0]), b)


def test_an_old_config_with_two_bar_widths_loads_when_they_agree(capsys):
    """Configs saved before the merge (policies/*.config.yaml) hold generator.gate_bar_width too."""
    data = {"generator": {"gate_bar_width": 0.225, "num_waypoints": 5}, "obstacles": {"num_trees": 2}}
    cfg = update(WorldCfg(), data, "old.yaml")
    assert cfg.obstacles.gate_bar_width == 0.225 and cfg.generator.num_waypoints == 5
    assert "gate_bar_width" in data["generator"]  # the caller's mapping is left as it was
    assert "old.yaml: generator.gate_bar_width is ignored (it is obstacles.gate_bar_width now" in capsys.readouterr().err
    both = update(WorldCfg(), {"generator": {"gate_bar_width": 0.3}, "obstacles": {"gate_bar_width": 0.3}}, "old2.yaml")
    assert both.obstacles.gate_bar_width == 0.3


@pytest.mark.parametrize("data, message", [
    ({"generator": {"gate_bar_width": 0.3}},
     r"old\.yaml: generator\.gate_bar_width: 0\.3 differs from obstacles\.gate_bar_width \(0\.225\)"),
    ({"generator": {"gate_bar_width": 0.3}, "obstacles": {"gate_bar_width": 0.4}},
     r"old\.yaml: generator\.gate_bar_width: 0\.3 differs from obstacles\.gate_bar_width \(0\.4\)"),
])
def test_an_old_config_whose_bar_widths_differ_is_an_error(data, message):
    with pytest.raises(ConfigError, match=message):
        update(WorldCfg(), data, "old.yaml")


def test_the_merged_field_is_found_under_a_prefix():
    from dronerace.env.config import EnvCfg

    with pytest.raises(ConfigError, match=r"run\.yaml: world\.generator\.gate_bar_width: 0\.5 differs from "
                                          r"world\.obstacles\.gate_bar_width \(0\.225\)"):
        update(EnvCfg(), {"world": {"generator": {"gate_bar_width": 0.5}}}, "run.yaml")
    with pytest.raises(ConfigError, match=r"x\.yaml: generator\.gate_bar_width: unknown field"):
        update(WaypointGenCfg(), {"gate_bar_width": 0.225}, "x.yaml", "generator.")
