"""Supersampling: k x k min-pool of a k-times finer render, so thin obstacles survive."""

from __future__ import annotations

import math
import re

import pytest
import torch
from sensor_scenes import MAX_DEPTH, identity_quat, one_prim_scene, random_poses, random_scene

from dronerace.env.config import load_env_cfg
from dronerace.errors import ConfigError
from dronerace.sensors.camera import render_depth
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.world.scene import Kind


def test_supersample_is_min_pool_of_fine_render():
    scene = random_scene(2, 12, 11)
    pos, quat = random_poses(2, 11)
    coarse = render_depth(scene, pos, quat, CameraCfg(width=8, height=6, supersample=3))
    fine = render_depth(scene, pos, quat, CameraCfg(width=24, height=18))
    expected = fine.reshape(2, 1, 6, 3, 8, 3).amin(dim=(3, 5))
    assert torch.equal(coarse, expected)


def test_thin_pole_between_pixel_centres_survives():
    # 16 px over 90 deg: f = 8 px. A 3 cm pole at 5 m, right of the axis on the ray of the first
    # 3x sub-pixel of column 8 (offset 0.5 / 24); column 8's own centre ray (1.5 / 24) passes 21 cm off
    pole = one_prim_scene(Kind.CYLINDER, (5.0, -5.0 * 0.5 / 24, 0.0), (0.03, 10.0, 0.0))
    plain = render_depth(pole, torch.zeros(1, 3), identity_quat(1), CameraCfg(width=16, height=9))
    assert (plain == 1.0).all()
    ss = render_depth(pole, torch.zeros(1, 3), identity_quat(1), CameraCfg(width=16, height=9, supersample=3))
    hit = ss[0, 0] < 1.0
    assert hit[:, 8].all() and hit.sum() == 9  # the whole column 8 and nothing else


def test_pole_between_the_shipped_rays_shows_at_k4():
    # the policy's 16x9 input (f = 8 px): the shipped k = 2 samples 32x18 rays, 1/16 apart in
    # tan(angle), i.e. 0.31 m at 5 m planar depth; k = 4 halves that. A 0.1 m pole at 5 m on the ray
    # of the first 4x sub-pixel of column 8 (tan = -0.5 / 32) is 0.078 m from the nearest 2x ray
    # (tan = -1 / 32) and 0.156 m from every other 4x ray, with a 0.05 m radius
    tan = 0.5 / 32
    pole = one_prim_scene(Kind.CYLINDER, (5.0, -5.0 * tan, 0.0), (0.05, 10.0, 0.0))
    pos, quat = torch.zeros(1, 3), identity_quat(1)
    for k in (1, 2):  # direct and today's shipped input: between the rays
        assert (render_depth(pole, pos, quat, CameraCfg(width=16, height=9, supersample=k)) == 1.0).all()
    img = render_depth(pole, pos, quat, CameraCfg(width=16, height=9, supersample=4))[0, 0]
    hit = img < 1.0
    assert hit[:, 8].all() and hit.sum() == 9  # the whole column 8 and nothing else
    # the ray passes through the axis: it enters the surface r before it along the horizontal
    expected = (5.0 - 0.05 / math.hypot(1.0, tan)) / MAX_DEPTH
    assert torch.allclose(img[:, 8], torch.full((9,), expected), atol=1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_supersampled_oracle_equals_warp(seed):
    scene = random_scene(3, 16, seed)
    pos, quat = random_poses(3, seed)
    cfg = CameraCfg(width=16, height=9, supersample=4)
    warp = render_depth(scene, pos, quat, cfg)
    oracle = render_depth(scene, pos, quat, CameraCfg(**{**vars(cfg), "backend": Backend.TORCH}))
    assert (oracle < 1.0).float().mean() > 0.3  # not empty views
    assert (warp - oracle).abs().max() <= 1e-3 / MAX_DEPTH  # 1 mm


@pytest.mark.parametrize("value, msg", [
    ("9", "command line: camera.supersample: 9 is out of range [1, 8]"),
    ("0", "command line: camera.supersample: 0 is out of range [1, 8]"),
    ("2.5", "command line: camera.supersample: expected an integer, got 2.5"),
    ("min", "command line: camera.supersample: expected an integer, got 'min'"),
])
def test_bad_supersample_in_env_config(value, msg):
    with pytest.raises(ConfigError, match=re.escape(msg)):
        load_env_cfg("depth", [f"camera.supersample={value}"])
