"""Bad inputs to the camera raise clear DroneraceErrors instead of crashing or rendering garbage."""

from __future__ import annotations

import pytest
import torch
from sensor_scenes import identity_quat, random_scene

from dronerace.errors import DroneraceError
from dronerace.sensors.camera import DepthCamera, render_depth
from dronerace.sensors.config import Backend, CameraCfg

CFG = CameraCfg(width=8, height=4)


@pytest.mark.parametrize("backend", [Backend.WARP, Backend.TORCH])
@pytest.mark.parametrize("pos, quat, msg", [
    (torch.zeros(3, 3), identity_quat(2), r"cam_pos_w has shape \(3, 3\), expected \(2, 3\)"),
    (torch.zeros(2, 2), identity_quat(2), r"cam_pos_w has shape \(2, 2\), expected \(2, 3\)"),
    (torch.zeros(2, 3), torch.zeros(2, 3), r"cam_quat_w has shape \(2, 3\), expected \(2, 4\)"),
    (torch.zeros(2, 3, dtype=torch.long), identity_quat(2), "cam_pos_w must be a float tensor"),
    ([[0.0] * 3] * 2, identity_quat(2), "cam_pos_w must be a torch tensor"),
])
def test_bad_pose(backend, pos, quat, msg):
    with pytest.raises(DroneraceError, match=msg):
        render_depth(random_scene(2, 4, 0), pos, quat, CameraCfg(width=8, height=4, backend=backend))


@pytest.mark.parametrize("backend", [Backend.WARP, Backend.TORCH])
@pytest.mark.parametrize("field, value, msg", [
    ("size", -1.0, "negative size"),
    ("size", float("nan"), "non-finite pos_w, quat_w or size"),
    ("pos_w", float("inf"), "non-finite pos_w, quat_w or size"),
    ("quat_w", 0.0, "zero quaternion"),
    ("kind", 9, "scene.kind has values outside"),
])
def test_bad_scene(backend, field, value, msg):
    scene = random_scene(2, 4, 0)
    scene.active[1, 2] = True
    getattr(scene, field)[1, 2] = value
    with pytest.raises(DroneraceError, match=msg):
        render_depth(scene, torch.zeros(2, 3), identity_quat(2), CameraCfg(width=8, height=4, backend=backend))


def test_bad_values_in_inactive_slots_are_ignored():
    scene = random_scene(2, 4, 0)
    scene.active[1, 2] = False
    scene.size[1, 2] = float("nan")
    out = render_depth(scene, torch.zeros(2, 3), identity_quat(2), CFG)
    assert torch.isfinite(out).all()


def test_bad_scene_shapes_and_type():
    scene = random_scene(2, 4, 0)
    scene.size = scene.size[:, :, :2]
    with pytest.raises(DroneraceError, match=r"scene.size has shape \(2, 4, 2\), expected \(2, 4, 3\)"):
        render_depth(scene, torch.zeros(2, 3), identity_quat(2), CFG)
    with pytest.raises(DroneraceError, match="scene must be a dronerace Scene, got dict"):
        render_depth({}, torch.zeros(2, 3), identity_quat(2), CFG)
    with pytest.raises(DroneraceError, match="cfg must be a CameraCfg, got dict"):
        render_depth(random_scene(2, 4, 0), torch.zeros(2, 3), identity_quat(2), {"width": 8})


def test_bad_change_keeps_the_previous_state():
    # a rejected re-pack leaves the camera as it was, and is retried until the scene is repaired
    scene = random_scene(2, 6, 3)
    cam = DepthCamera(CFG)
    before = cam.render(scene, torch.zeros(2, 3), identity_quat(2))
    env0 = torch.tensor([0])
    good, bad = scene.select(env0), scene.select(env0)
    bad.size[0, 0] = -1.0
    bad.active[0, 0] = True
    scene.assign(env0, bad)
    for _ in range(2):
        with pytest.raises(DroneraceError, match="negative size"):
            cam.render(scene, torch.zeros(2, 3), identity_quat(2))
    scene.assign(env0, good)
    assert torch.equal(cam.render(scene, torch.zeros(2, 3), identity_quat(2)), before)
    cam.close()
