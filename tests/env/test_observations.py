"""Observation layout, normalization, clamping and NaN handling against hand-computed values."""

import math

import pytest
import torch
from torch.testing import assert_close

from dronerace.env.config import ObsCfg
from dronerace.env.observations import (POLICY_DIM, STATE_DIM, WAYPOINT_DIM, clearance, drone_state,
                                        gather_waypoint, observed_waypoints, waypoint_info)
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


def test_gather_waypoint_and_clearance():
    values = torch.arange(24.0).reshape(2, 4, 3)
    assert_close(gather_waypoint(values, torch.tensor([3, 0])), torch.tensor([[9.0, 10, 11], [12, 13, 14]]))
    assert_close(clearance(torch.tensor([-10.0, 2.5]), CFG), torch.tensor([[-1.0], [0.5]]))


def test_nearest_geometry_hand_computed():
    from dronerace.env.observations import PRIMITIVE_DIM, nearest_geometry
    from dronerace.world.scene import Kind, Scene, Tag

    scene = Scene.empty(1, 4)
    # a 1 x 2 x 3 m box (half-extents 0.5, 1, 1.5) 4 m north of the drone, yawed 90 deg; a sphere
    # of radius 1 at 10 m east; an inactive slot; a gate bar 1 m away, which the group leaves out.
    # Ground 2 m below the drone.
    scene.kind[0] = torch.tensor([Kind.BOX, Kind.SPHERE, Kind.BOX, Kind.BOX])
    scene.pos_w[0] = torch.tensor([[0.0, 4.0, 1.0], [10.0, 0.0, 1.0], [0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    scene.quat_w[0, 0] = rot_z(torch.tensor([math.pi / 2]))[0]
    scene.size[0, 0] = torch.tensor([0.5, 1.0, 1.5])
    scene.size[0, 1, 0] = 1.0
    scene.size[0, 3] = 0.05
    scene.active[0] = torch.tensor([True, True, False, True])
    scene.tag[0] = torch.tensor([Tag.WALL, Tag.ORBIT, Tag.WALL, Tag.GATE])
    scene.ground_z[:] = -1.0
    cfg = ObsCfg(geometry=3)
    # the drone at (0, 0, 1), yawed 90 deg: body x = world north, body y = world west
    pos, quat, still = torch.tensor([[0.0, 0.0, 1.0]]), rot_z(torch.tensor([math.pi / 2])), torch.zeros(1, 3)
    out = nearest_geometry(scene, pos, quat, still, cfg)
    assert out.shape == (1, 3 * PRIMITIVE_DIM + 1)
    box, sphere, empty = out[0, :-1].view(3, PRIMITIVE_DIM)
    # box: 4 m ahead (0.4 of 10 m); its local x (yawed to world north) is body x, its local z body z;
    # its half-extent along north is hx = 0.5, so its near face is 3.5 m away: nearness 1 - 3.5 / 10
    w = 0.65
    assert_close(box, w * torch.tensor([1.0, 1, 0, 0, 0, 0.4, 0.0, 0.0, 1, 0, 0, 0, 0, 1, 0.05, 0.1, 0.15]),
                 atol=1e-6, rtol=0)
    # sphere: 10 m east = body -y (clamped to -1); its local x (world east) is body -y; 9 m away: w = 0.1
    assert_close(sphere, 0.1 * torch.tensor([1.0, 0, 0, 0, 1, 0.0, -1.0, 0.0, 0, -1, 0, 0, 0, 1, 0.1, 0, 0]),
                 atol=1e-6, rtol=0)
    assert bool((empty == 0).all())
    assert out[0, -1].item() == pytest.approx(2.0 / 5)  # height above the ground / clearance_max
    # flying east at 10 m/s with a 0.8 s look-ahead: ranked from (8, 0, 1), the sphere (1 m away) comes first
    ahead = nearest_geometry(scene, pos, quat, torch.tensor([[10.0, 0.0, 0.0]]), ObsCfg(geometry=3, geometry_lookahead=0.8))
    first = ahead[0, :-1].view(3, PRIMITIVE_DIM)[0]
    assert first[4].item() > 0 and first[0].item() == pytest.approx(0.9)  # a sphere, nearness 1 - 1 / 10
