"""Supersampling: k x k min-pool of a k-times finer render, so thin obstacles survive."""

from __future__ import annotations

import torch
from sensor_scenes import identity_quat, one_prim_scene, random_poses, random_scene

from dronerace.sensors.camera import render_depth
from dronerace.sensors.config import CameraCfg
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
