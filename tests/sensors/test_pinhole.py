"""Intrinsics, pixel rays, camera pose and mount sampling against hand-computed values."""

from __future__ import annotations

import math
import re

import pytest
import torch
from sensor_scenes import identity_quat

from dronerace.cfg import update
from dronerace.errors import ConfigError
from dronerace.sensors.camera import DepthCamera, check_cfg
from dronerace.sensors.config import CameraCfg
from dronerace.sensors.pinhole import camera_pose_w, focal_px, ray_dirs_c, sample_mounts
from dronerace.sim.frames import quat_rotate, rot_z


def test_focal_of_paper_camera():
    assert focal_px(480, 90.0) == pytest.approx(240.0)
    assert focal_px(64, 60.0) == pytest.approx(32.0 / math.tan(math.radians(30.0)))


def test_ray_dirs_pixel_centres():
    d = ray_dirs_c(2, 2, focal=1.0)
    assert d.shape == (2, 2, 3)
    # top-left pixel centre is 0.5 px left of and above the principal point: +y (left), +z (up)
    torch.testing.assert_close(d[0, 0], torch.tensor([1.0, 0.5, 0.5]))
    torch.testing.assert_close(d[1, 1], torch.tensor([1.0, -0.5, -0.5]))
    torch.testing.assert_close(d[0, 1], torch.tensor([1.0, -0.5, 0.5]))
    # odd size: the centre pixel looks exactly along the optical axis
    torch.testing.assert_close(ray_dirs_c(3, 3, 2.0)[1, 1], torch.tensor([1.0, 0.0, 0.0]))


def test_camera_pose_tilt_and_mount():
    drone_pos = torch.tensor([[1.0, 2.0, 3.0]])
    yaw90 = rot_z(torch.tensor([math.pi / 2]))
    mount = torch.tensor([[0.08, 0.0, 0.015]])
    pos, quat = camera_pose_w(drone_pos, yaw90, mount, torch.tensor([math.radians(30.0)]))
    torch.testing.assert_close(pos, torch.tensor([[1.0, 2.08, 3.015]]))
    axis = quat_rotate(quat, torch.tensor([[1.0, 0.0, 0.0]]))
    # yawed to +y, pitched 30 deg up
    torch.testing.assert_close(axis, torch.tensor([[0.0, math.cos(math.pi / 6), 0.5]]), atol=1e-6, rtol=0)


def test_sample_mounts_ranges_and_determinism():
    cfg = CameraCfg()
    pos, tilt = sample_mounts(cfg, 2000, torch.Generator().manual_seed(3))
    pos2, tilt2 = sample_mounts(cfg, 2000, torch.Generator().manual_seed(3))
    assert torch.equal(pos, pos2) and torch.equal(tilt, tilt2)
    assert pos.shape == (2000, 3) and tilt.shape == (2000,)
    assert (pos[:, 1] == 0).all()  # the original fixes y (d_y_max = 0)
    assert ((pos[:, 0] - 0.08).abs() <= 0.01 + 1e-7).all() and ((pos[:, 2] - 0.015).abs() <= 0.01 + 1e-7).all()
    assert (pos[:, 0] - 0.08).abs().max() > 0.009  # the range is used, not just the nominal value
    deg = torch.rad2deg(tilt)
    assert ((deg - 30).abs() <= 5 + 1e-4).all() and (deg - 30).abs().max() > 4.9


@pytest.mark.parametrize("field, value, msg", [
    ("hfov_deg", 180.0, "hfov_deg: 180.0 is out of range [1, 179]"),
    ("hfov_deg", 0.0, "hfov_deg: 0.0 is out of range"),
    ("hfov_deg", -10.0, "hfov_deg: -10.0 is out of range"),
    ("width", 0, "width: 0 is out of range [1, 4096]"),
    ("height", -3, "height: -3 is out of range"),
    ("supersample", 0, "supersample: 0 is out of range"),
    ("supersample", 9, "supersample: 9 is out of range [1, 8]"),
])
def test_bad_cfg_is_rejected(field, value, msg):
    with pytest.raises(ConfigError, match=re.escape(msg)):
        DepthCamera(CameraCfg(**{field: value}))
    with pytest.raises(ConfigError, match="cpu.yaml: " + field):
        update(CameraCfg(), {field: value}, "cpu.yaml")


def test_cfg_unknown_key_and_backend():
    with pytest.raises(ConfigError, match="did you mean 'width'"):
        update(CameraCfg(), {"widht": 64}, "cpu.yaml")
    with pytest.raises(ConfigError, match="backend: 'opengl' is not one of warp, torch"):
        update(CameraCfg(), {"backend": "opengl"}, "cpu.yaml")
    assert check_cfg(CameraCfg(width=64, height=36)).width == 64
    assert DepthCamera(CameraCfg(width=7, height=5)).cfg.height == 5
    assert identity_quat(1).shape == (1, 4)
