"""Waypoints: corner order, dummy waypoint, partial updates."""

from __future__ import annotations

import math

import torch
from torch.testing import assert_close

from dronerace.sim.frames import quat_from_euler
from dronerace.world.waypoints import Waypoints


def _wps(n: int = 2) -> Waypoints:
    yaw = torch.tensor([[0.0, math.pi / 2]]).repeat(n, 1)
    z = torch.zeros_like(yaw)
    return Waypoints(
        pos_w=torch.tensor([[[0.0, 0.0, 1.0], [5.0, 2.0, 3.0]]]).repeat(n, 1, 1),
        quat_w=quat_from_euler(z, z, yaw),
        width=torch.tensor([[2.0, 1.0]]).repeat(n, 1),
        height=torch.tensor([[1.0, 3.0]]).repeat(n, 1),
        gate=torch.tensor([[False, True]]).repeat(n, 1),
    )


def test_corners_order_and_values():
    c = _wps().corners_w()
    assert c.shape == (2, 2, 4, 3)
    # identity attitude: upper-left (+y,+z), upper-right (-y,+z), lower-right, lower-left
    assert_close(c[0, 0], torch.tensor([[0.0, 1.0, 1.5], [0.0, -1.0, 1.5], [0.0, -1.0, 0.5], [0.0, 1.0, 0.5]]))
    # yaw 90 deg: waypoint y-axis = world -x
    assert_close(c[0, 1, 0], torch.tensor([4.5, 2.0, 4.5]), atol=1e-6, rtol=0)


def test_append_dummy_goes_along_last_normal():
    wp = _wps().append_dummy(10.0)
    assert wp.num_waypoints == 3
    assert_close(wp.pos_w[0, 2], torch.tensor([5.0, 12.0, 3.0]), atol=1e-5, rtol=0)
    assert not wp.gate[:, 2].any()
    assert_close(wp.quat_w[:, 2], wp.quat_w[:, 1])
    assert_close(wp.width[:, 2], wp.width[:, 1])


def test_select_and_assign_touch_only_given_envs():
    wp = _wps(3)
    other = _wps(1)
    other.pos_w += 100.0
    before = wp.pos_w.clone()
    wp.assign(torch.tensor([1]), other)
    assert_close(wp.pos_w[1], before[1] + 100.0)
    assert_close(wp.pos_w[[0, 2]], before[[0, 2]])
    assert_close(wp.select(torch.tensor([1])).pos_w, other.pos_w)
