"""Invariants of the exact geometry: the closed-form segment-box distance is the minimum along the
segment, and contact and clearance do not change under a rigid motion of drone and scene together."""

from __future__ import annotations

import math
from dataclasses import replace

import torch
from collision_scenes import random_one_prim_scene, random_quat
from hypothesis import given, settings
from hypothesis import strategies as st

from dronerace.sim.frames import quat_mul, quat_rotate
from dronerace.world._geom import point_box_sd, segment_box_distance
from dronerace.world.collision import collision_info
from dronerace.world.distance import drone_clearance

coord = st.floats(-2.0, 2.0, allow_nan=False, width=64)
half = st.floats(0.01, 1.0, allow_nan=False, width=64)


@settings(max_examples=60, deadline=None)
@given(st.tuples(coord, coord, coord), st.tuples(coord, coord, coord), st.tuples(half, half, half))
def test_segment_box_distance_is_the_minimum_along_the_segment(p0, d, h):
    p0, d, h = (torch.tensor(x, dtype=torch.float64) for x in (p0, d, h))
    got = float(segment_box_distance(p0, d, h))
    t = torch.linspace(0, 1, 4001, dtype=torch.float64).unsqueeze(-1)
    sampled = point_box_sd(p0 + t * d, h).clamp_min(0)
    # the closed form is a real distance at some t, and no sample beats it; samples are
    # 1/4000 of the segment apart, so the sampled minimum is within |d| / 8000 of the true one
    assert got <= float(sampled.min()) + 1e-12
    assert got >= float(sampled.min()) - float(d.norm()) / 8000 - 1e-12


@settings(max_examples=5, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_rigid_motion_changes_nothing(seed):
    gen = torch.Generator().manual_seed(seed)
    n = 12
    scene = random_one_prim_scene(n, gen)
    pos, quat = 0.05 * torch.randn(n, 3, generator=gen), random_quat(n, gen)
    turn = random_quat(n, gen)
    shift = 20.0 * torch.randn(n, 3, generator=gen)
    moved = replace(scene, pos_w=quat_rotate(turn.unsqueeze(1), scene.pos_w) + shift.unsqueeze(1),
                    quat_w=quat_mul(turn.unsqueeze(1), scene.quat_w))
    pos2, quat2 = quat_rotate(turn, pos) + shift, quat_mul(turn, quat)
    d1, d2 = drone_clearance(scene, pos, quat), drone_clearance(moved, pos2, quat2)
    torch.testing.assert_close(d1, d2, atol=2e-5, rtol=0)  # float32 inputs 20 m away: ~1e-6 m
    sure = d1.abs() > 1e-4  # a moved contact may flip only within round-off of touching
    h1, h2 = collision_info(scene, pos, quat).hit, collision_info(moved, pos2, quat2).hit
    assert torch.equal(h1[sure], h2[sure])
    assert math.isfinite(float(d1.sum()))
