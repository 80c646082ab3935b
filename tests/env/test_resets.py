"""Random agent initialization: ranges, attitude modes, no spawn-direction bias, collision fallback."""

import math
from dataclasses import replace

import torch
from torch.testing import assert_close

from dronerace.env.config import STRESS_INIT, InitCfg
from dronerace.env.resets import line_frame, safe_init, sample_init
from dronerace.sim.frames import quat_from_euler, quat_rotate, quat_rotate_inv

N = 8


def segment(n: int = N):
    """Waypoint 0 at the origin (yawed 30 deg, rolled 0.2), waypoint 1 at (6, 8, 0) m."""
    q0 = quat_from_euler(torch.full((n,), 0.2), torch.zeros(n), torch.full((n,), math.radians(30)))
    return torch.zeros(n, 3), q0, torch.tensor([[6.0, 8.0, 0.0]]).repeat(n, 1)


def gen(seed: int = 0) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def test_line_frame_points_x_at_waypoint_1():
    p0, q0, p1 = segment()
    x_axis = quat_rotate(line_frame(p0, q0, p1), torch.tensor([1.0, 0.0, 0.0]).expand(N, 3))
    assert_close(x_axis, torch.tensor([[0.6, 0.8, 0.0]]).repeat(N, 1), atol=1e-6, rtol=0)


def test_position_on_the_line_without_lateral_offset():
    p0, q0, p1 = segment()
    cfg = replace(InitCfg(), along_line=(0.5, 0.5), lateral_max=0.0)
    s = sample_init(p0, q0, p1, cfg, gen())
    assert_close(s.pos_w, torch.tensor([[3.0, 4.0, 0.0]]).repeat(N, 1))


def test_lateral_offset_is_perpendicular_and_bounded():
    p0, q0, p1 = segment()
    cfg = replace(InitCfg(), along_line=(0.0, 0.0), lateral_max=2.0)
    s = sample_init(p0, q0, p1, cfg, gen())
    along = (s.pos_w * torch.tensor([0.6, 0.8, 0.0])).sum(-1)
    assert_close(along, torch.zeros(N), atol=1e-5, rtol=0)
    assert (s.pos_w.norm(dim=-1) <= 2.0 + 1e-5).all()


def test_lateral_direction_is_unbiased():
    # the original's quaternion reorder bug put ~60% of spawns on the right; here it is 50%
    n = 4000
    p0, q0, p1 = segment(n)
    cfg = replace(InitCfg(), along_line=(0.0, 0.0))
    s = sample_init(p0, q0, p1, cfg, gen(1))
    right = quat_rotate_inv(line_frame(p0, q0, p1), s.pos_w)[:, 1] < 0
    assert abs(right.float().mean().item() - 0.5) < 0.03


def test_attitude_modes_and_ranges():
    p0, q0, p1 = segment()
    s = sample_init(p0, q0, p1, replace(InitCfg(), line_attitude_prob=0.0), gen())
    assert_close(s.quat_w, q0)
    s = sample_init(p0, q0, p1, replace(STRESS_INIT, line_attitude_prob=1.0, roll_max=0.0), gen())
    assert_close(s.quat_w, line_frame(p0, q0, p1))
    vel_b = quat_rotate_inv(s.quat_w, s.vel_w)
    assert (vel_b.abs() <= STRESS_INIT.lin_vel_max + 1e-5).all()
    assert (s.ang_vel_b.abs() <= STRESS_INIT.ang_vel_max).all()
    assert (s.action[:, [0, 1, 3]].abs() <= STRESS_INIT.aer_max).all()
    assert ((s.action[:, 2] >= -1.0) & (s.action[:, 2] <= 0.0)).all()


def test_same_seed_same_spawns():
    p0, q0, p1 = segment()
    a = sample_init(p0, q0, p1, InitCfg(), gen(5))
    b = sample_init(p0, q0, p1, InitCfg(), gen(5))
    assert torch.equal(a.pos_w, b.pos_w) and torch.equal(a.action, b.action)


def test_colliding_spawns_are_redrawn_then_fall_back():
    p0, q0, p1 = segment()
    cfg = replace(InitCfg(), along_line=(0.0, 0.25), lateral_max=2.0, spawn_tries=8)
    # "obstacle": everything with y > 0 collides -> redraws end on the y <= 0 side
    state, fallback = safe_init(p0, q0, p1, cfg, gen(), lambda pos, quat: pos[:, 1] > 0.0)
    assert (state.pos_w[~fallback, 1] <= 0.0).all()
    assert_close(state.pos_w[fallback], p0[fallback])
    # nothing is safe: every env falls back to waypoint 0's centre
    state, fallback = safe_init(p0, q0, p1, cfg, gen(), lambda pos, quat: torch.ones(len(pos), dtype=torch.bool))
    assert fallback.all()
    assert_close(state.pos_w, p0)


def test_the_first_safe_try_is_kept():
    """All first tries collide, every second one is safe: each env gets its second try (rows K..2K-1
    of the try-major batch), and no env falls back."""
    p0, q0, p1 = segment()
    k, cfg = len(p0), replace(InitCfg(), spawn_tries=3)
    rows = torch.arange(3 * k)
    state, fallback = safe_init(p0, q0, p1, cfg, gen(2), lambda pos, quat: rows < k)
    drawn = sample_init(p0.repeat(3, 1), q0.repeat(3, 1), p1.repeat(3, 1), cfg, gen(2))
    assert not fallback.any()
    assert torch.equal(state.pos_w, drawn.pos_w[k:2 * k]) and torch.equal(state.action, drawn.action[k:2 * k])
