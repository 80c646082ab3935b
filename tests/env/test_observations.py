"""Observation layout, normalization, clamping and NaN handling against hand-computed values."""

import math

import torch
from torch.testing import assert_close

from dronerace.env.config import ObsCfg
from dronerace.env.observations import (
    POLICY_DIM,
    STATE_DIM,
    WAYPOINT_DIM,
    drone_state,
    gather_waypoint,
    observed_waypoints,
    waypoint_info,
)
from dronerace.sim.frames import rot_z
from dronerace.world.waypoints import Waypoints

CFG = ObsCfg()
IDENTITY = torch.tensor([[1.0, 0.0, 0.0, 0.0]])


def test_dimensions_match_the_paper():
    assert (STATE_DIM, WAYPOINT_DIM, POLICY_DIM) == (18, 17, 56)


def test_drone_state_layout_and_clamping():
    yaw90 = rot_z(torch.tensor([math.pi / 2]))
    out = drone_state(pos_w=torch.tensor([[5.0, 0.0, 80.0]]), spawn_pos_w=torch.tensor([[1.0, 0.0, 0.0]]),
                      quat_w=yaw90, vel_w=torch.tensor([[30.0, -10.0, 0.0]]),
                      ang_vel_b=torch.tensor([[6.0, 0.0, -24.0]]), cfg=CFG)
    expected = torch.tensor([[
        0.1, 0.0, 1.0,  # (4, 0, 80) / 40, z clamped
        0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 1.0,  # x_B, y_B, z_B of a 90 deg yaw
        1.0, -0.5, 0.0,  # (30, -10, 0) / 20, clamped
        0.5, 0.0, -1.0,  # (6, 0, -24) / 12, clamped
    ]])
    assert_close(out, expected, atol=1e-6, rtol=0)


def test_waypoint_info_hand_computed():
    corners = torch.tensor([[[10.0, 1, 1], [10, -1, 1], [10, -1, -1], [10, 1, -1]]])
    yaw90 = rot_z(torch.tensor([math.pi / 2]))
    out = waypoint_info(torch.zeros(1, 3), yaw90, torch.tensor([[10.0, 0, 0]]), IDENTITY, corners, CFG)
    length = math.sqrt(102.0)
    assert out.shape == (1, 17)
    assert_close(out[0, 0], torch.tensor(1.0))  # gate normal points along drone -> centre
    assert_close(out[0, 1:5], torch.full((4,), length / 20.0))
    # corner (10, 1, 1) in the body frame of a drone yawed 90 deg: (1, -10, 1) / |.|
    assert_close(out[0, 5:8], torch.tensor([1.0, -10.0, 1.0]) / length)
    assert_close(out[0, 8:11], torch.tensor([-1.0, -10.0, 1.0]) / length)


def test_waypoint_info_clamps_far_corners_and_zeroes_nan():
    far = torch.tensor([[[100.0, 1, 1], [100, -1, 1], [100, -1, -1], [100, 1, -1]]])
    out = waypoint_info(torch.zeros(1, 3), IDENTITY, torch.tensor([[100.0, 0, 0]]), IDENTITY, far, CFG)
    assert_close(out[0, 1:5], torch.ones(4))
    # drone exactly at the waypoint centre: cosine similarity 0/0 -> 0
    at_centre = waypoint_info(torch.tensor([[100.0, 0, 0]]), IDENTITY, torch.tensor([[100.0, 0, 0]]),
                              IDENTITY, far, CFG)
    assert torch.isfinite(at_centre).all()
    assert at_centre[0, 0] == 0.0


def test_observed_waypoints_uses_target_and_next_clamped_to_last():
    g = 3
    wps = Waypoints(pos_w=torch.tensor([[[0.0, 0, 0], [10, 0, 0], [16, 0, 0]]]).repeat(2, 1, 1),
                    quat_w=IDENTITY.repeat(2, g, 1), width=torch.full((2, g), 2.0),
                    height=torch.full((2, g), 2.0), gate=torch.zeros(2, g, dtype=torch.bool))
    target = torch.tensor([1, 2])
    out = observed_waypoints(torch.zeros(2, 3), IDENTITY.repeat(2, 1), wps.pos_w, wps.quat_w,
                             wps.corners_w(), target, CFG)
    assert out.shape == (2, 34)
    dist = lambda x: math.sqrt(x * x + 2.0) / 20.0  # noqa: E731
    assert_close(out[0, 1], torch.tensor(dist(10.0)))
    assert_close(out[0, 18], torch.tensor(dist(16.0)))
    assert_close(out[1, 1], torch.tensor(dist(16.0)))
    assert_close(out[1, 18], torch.tensor(dist(16.0)))  # index clamped to the last waypoint
    assert (out.abs() <= 1.0 + 1e-6).all()


def test_gather_waypoint():
    values = torch.arange(24.0).reshape(2, 4, 3)
    assert_close(gather_waypoint(values, torch.tensor([3, 0])), torch.tensor([[9.0, 10, 11], [12, 13, 14]]))
