"""Cross-check against an independent ray caster (Open3D / Embree) on tessellated copies."""

from __future__ import annotations

import pytest
from sensor_scenes import MAX_DEPTH, random_poses, random_scene

from dronerace.sensors.camera import render_depth
from dronerace.sensors.config import CameraCfg
from dronerace.sensors.tessellate import tessellate_env

pytest.importorskip("open3d")

from dronerace.sensors.open3d_caster import Open3DCaster


def test_warp_agrees_with_embree_on_tessellated_scene():
    scene = random_scene(3, 20, 21)
    pos, quat = random_poses(3, 21)
    cfg = CameraCfg(width=32, height=18)
    ours = render_depth(scene, pos, quat, cfg)
    theirs = Open3DCaster(scene, segments=64).render(pos, quat, cfg)
    diff = (ours - theirs).abs() * MAX_DEPTH
    assert (ours < 1).float().mean() > 0.3
    # inscribed polygons sit up to r (1 - cos(pi / 64)) = 1.1 mm inside; silhouettes shift a little
    assert (diff <= 5e-3).float().mean() >= 0.99
    both = (ours < 1) & (theirs < 1)
    assert diff[both].median() <= 1e-3


def test_tessellation_counts():
    scene = random_scene(1, 4, 0)  # kinds 0..3 in order: box, capsule, cylinder, sphere
    scene.active[:] = True
    verts, tris = tessellate_env(scene, 0, segments=8)
    # box 12; capsule 2 caps of 2 rings + side: (2*2+1) bands * 8 * 2; cylinder 3 bands; sphere 4 bands
    assert tris.shape[0] == 12 + 5 * 16 + 3 * 16 + 4 * 16 + 2
    assert int(tris.max()) == verts.shape[0] - 1
