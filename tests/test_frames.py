"""Quaternion helpers against hand-computed rotations and invariants."""

import math

import torch

from dronerace.sim import frames


def test_rotate_about_z_by_90_degrees_maps_x_to_y():
    q = frames.rot_z(torch.tensor(math.pi / 2))
    v = frames.quat_rotate(q, torch.tensor([1.0, 0.0, 0.0]))
    torch.testing.assert_close(v, torch.tensor([0.0, 1.0, 0.0]), atol=1e-6, rtol=0)


def test_euler_order_is_z_then_y_then_x():
    roll, pitch, yaw = torch.tensor(0.3), torch.tensor(-0.2), torch.tensor(1.1)
    q = frames.quat_from_euler(roll, pitch, yaw)
    r = frames.quat_to_rotmat(q)
    rz = frames.quat_to_rotmat(frames.rot_z(yaw))
    ry = frames.quat_to_rotmat(frames.rot_y(pitch))
    rx = frames.quat_to_rotmat(frames.rot_x(roll))
    torch.testing.assert_close(r, rz @ ry @ rx, atol=1e-6, rtol=0)
    torch.testing.assert_close(frames.quat_to_euler(q), torch.stack((roll, pitch, yaw)), atol=1e-5, rtol=0)


def test_rotmat_roundtrip_and_inverse_rotation(gen):
    q = frames.quat_normalize(torch.randn(64, 4, generator=gen))
    q2 = frames.rotmat_to_quat(frames.quat_to_rotmat(q))
    same = torch.minimum((q - q2).abs().amax(-1), (q + q2).abs().amax(-1))
    assert same.max() < 1e-5
    v = torch.randn(64, 3, generator=gen)
    torch.testing.assert_close(frames.quat_rotate_inv(q, frames.quat_rotate(q, v)), v, atol=1e-5, rtol=0)
    torch.testing.assert_close(frames.quat_rotate(q, v), (frames.quat_to_rotmat(q) @ v[..., None])[..., 0],
                               atol=1e-5, rtol=0)


def test_quat_mul_composes_rotations(gen):
    a = frames.quat_normalize(torch.randn(8, 4, generator=gen))
    b = frames.quat_normalize(torch.randn(8, 4, generator=gen))
    lhs = frames.quat_to_rotmat(frames.quat_mul(a, b))
    rhs = frames.quat_to_rotmat(a) @ frames.quat_to_rotmat(b)
    torch.testing.assert_close(lhs, rhs, atol=1e-5, rtol=0)
