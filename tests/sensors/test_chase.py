"""The chase view: a pure (scene, drone pose) -> RGB image function on the depth renderer."""

import math

import pytest
import torch

from dronerace.errors import DroneraceError
from dronerace.sensors.chase import DRONE_RGB, MARK_RGB, SKY_RGB, ChaseCfg, chase_pose_w, chase_view
from dronerace.sensors.config import Backend
from dronerace.sim.frames import quat_from_euler, quat_rotate
from dronerace.world.scene import Kind, Scene

SMALL = ChaseCfg(width=32, height=18)


def _box_scene(n: int) -> Scene:
    """A 1 m cube 5 m ahead of the origin in every env, no ground."""
    scene = Scene.empty(n, 1, "cpu")
    scene.kind[:] = int(Kind.BOX)
    scene.pos_w[:] = torch.tensor([5.0, 0.0, 0.0])
    scene.quat_w[:] = torch.tensor([1.0, 0.0, 0.0, 0.0])
    scene.size[:] = torch.tensor([1.0, 1.0, 1.0])
    scene.active[:] = True
    return scene


def test_camera_sits_behind_and_above_along_the_heading_and_looks_at_the_drone():
    pos = torch.tensor([[1.0, 2.0, 3.0]])
    quat = quat_from_euler(torch.tensor([0.4]), torch.tensor([0.3]), torch.tensor([math.pi / 2]))  # yaw 90 deg
    cam_pos, cam_quat = chase_pose_w(pos, quat, SMALL)
    torch.testing.assert_close(cam_pos, torch.tensor([[1.0, 2.0 - SMALL.back, 3.0 + SMALL.up]]))
    axis = quat_rotate(cam_quat, torch.tensor([[1.0, 0.0, 0.0]]))
    torch.testing.assert_close(axis, torch.nn.functional.normalize(pos - cam_pos, dim=-1))


def test_image_shades_the_box_marks_the_drone_and_matches_the_torch_oracle():
    scene = _box_scene(2)
    pos = torch.zeros(2, 3)
    quat = torch.tensor([[1.0, 0, 0, 0]]).repeat(2, 1)
    marks = torch.tensor([[[10.0, 0.0, 3.0]], [[-10.0, 0.0, 0.0]]])  # env 1's mark is behind the camera
    image = chase_view(scene, pos, quat, SMALL, marks_w=marks)
    assert image.shape == (2, 18, 32, 3) and image.dtype == torch.uint8
    assert (image[:, 0, 0] == torch.tensor(SKY_RGB, dtype=torch.uint8)).all()  # top corner: sky
    assert (image[:, 9, 16] == torch.tensor(DRONE_RGB, dtype=torch.uint8)).all()  # the drone at the centre
    grey = (image[..., 0] == image[..., 1]) & (image[..., 1] == image[..., 2])
    assert grey.any()  # the box, shaded by depth
    is_mark = (image == torch.tensor(MARK_RGB, dtype=torch.uint8)).all(-1)
    assert is_mark[0].any() and not is_mark[1].any()
    oracle = chase_view(scene, pos, quat, ChaseCfg(width=32, height=18, backend=Backend.TORCH), marks_w=marks)
    assert (image.int() - oracle.int()).abs().max() <= 1


def test_bad_marks_raise():
    with pytest.raises(DroneraceError, match=r"\(N, M, 3\)"):
        chase_view(_box_scene(1), torch.zeros(1, 3), torch.tensor([[1.0, 0, 0, 0]]), SMALL, marks_w=torch.zeros(1, 3))
