"""Frames, quaternion order and rotation helpers, defined once for the whole package.

Conventions (every other module refers here):

* **World frame** ``_w``: right-handed, x forward/east, y left/north, z **up** (FLU-style, ENU-like).
  Gravity is (0, 0, -g).
* **Body frame** ``_b``: FLU (x forward, y left, z up), origin at the centre of mass. The rigid-body
  state (position, attitude, world velocity, body rates) lives in world/FLU.
* **Controller frame**: FRD (x forward, y right, z down), as in Betaflight. Rates, the mixer,
  rotor positions and rotor torques are FRD. ``FLU_TO_FRD = diag(1, -1, -1)`` maps one to the
  other (it is its own inverse).
* **Quaternions** are ``(w, x, y, z)``, Hamilton product, unit norm. ``quat_wb`` rotates a body
  vector into the world frame: ``v_w = R(q) v_b``.
* **Euler angles** (roll, pitch, yaw) mean ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (intrinsic
  z-y'-x'').

All functions are batched over any leading dimensions and device-agnostic.
"""

from __future__ import annotations

import torch
from torch import Tensor

FLU_TO_FRD = (1.0, -1.0, -1.0)
"""Diagonal of the FLU <-> FRD axis flip (its own inverse)."""


def quat_mul(a: Tensor, b: Tensor) -> Tensor:
    """Hamilton product ``a ⊗ b``. a, b: (..., 4) (w, x, y, z). Returns (..., 4)."""
    aw, ax, ay, az = a.unbind(-1)
    bw, bx, by, bz = b.unbind(-1)
    return torch.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        dim=-1,
    )


def quat_conj(q: Tensor) -> Tensor:
    """Conjugate (inverse of a unit quaternion). q: (..., 4). Returns (..., 4)."""
    return torch.cat((q[..., :1], -q[..., 1:]), dim=-1)  # no per-call constant (a host copy on CUDA)


def mirror_y(v: Tensor) -> Tensor:
    """A point or vector mirrored in the xz-plane: (x, y, z) -> (x, -y, z). v: (..., 3)."""
    return v * v.new_tensor((1.0, -1.0, 1.0))


def quat_mirror_y(q: Tensor) -> Tensor:
    """The attitude of a mirrored body in the mirrored world, R -> S R S with S = diag(1, -1, 1):
    (w, x, y, z) -> (w, -x, y, -z). q: (..., 4)."""
    return q * q.new_tensor((1.0, -1.0, 1.0, -1.0))


def quat_normalize(q: Tensor) -> Tensor:
    """Unit quaternion. q: (..., 4). Returns (..., 4)."""
    return q / q.norm(dim=-1, keepdim=True).clamp_min(1e-12)


def quat_rotate(q: Tensor, v: Tensor) -> Tensor:
    """Rotate vectors by unit quaternions: ``R(q) v``. q: (..., 4); v: (..., 3). Returns (..., 3)."""
    qv = q[..., 1:]
    t = 2.0 * torch.cross(qv, v, dim=-1)
    return v + q[..., :1] * t + torch.cross(qv, t, dim=-1)


def quat_rotate_inv(q: Tensor, v: Tensor) -> Tensor:
    """Rotate vectors by the inverse rotation: ``R(q)^T v``. q: (..., 4); v: (..., 3)."""
    return quat_rotate(quat_conj(q), v)


def quat_to_rotmat(q: Tensor) -> Tensor:
    """Rotation matrix of unit quaternions. q: (..., 4). Returns (..., 3, 3), columns = rotated axes."""
    w, x, y, z = q.unbind(-1)
    return torch.stack(
        (
            1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
            2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
            2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y),
        ),
        dim=-1,
    ).reshape(q.shape[:-1] + (3, 3))


def rotmat_to_quat(r: Tensor) -> Tensor:
    """Unit quaternion (w >= 0) of rotation matrices. r: (..., 3, 3). Returns (..., 4).

    Uses the numerically stable branch on the largest of (trace, diagonal entries).
    """
    m00, m11, m22 = r[..., 0, 0], r[..., 1, 1], r[..., 2, 2]
    cands = torch.stack(
        (
            1 + m00 + m11 + m22,
            1 + m00 - m11 - m22,
            1 - m00 + m11 - m22,
            1 - m00 - m11 + m22,
        ),
        dim=-1,
    )
    k = cands.argmax(dim=-1, keepdim=True)
    s = 2.0 * cands.gather(-1, k).clamp_min(1e-12).sqrt()  # s = 4 * |component k|
    d21 = r[..., 2, 1] - r[..., 1, 2]
    d02 = r[..., 0, 2] - r[..., 2, 0]
    d10 = r[..., 1, 0] - r[..., 0, 1]
    s01 = r[..., 0, 1] + r[..., 1, 0]
    s02 = r[..., 0, 2] + r[..., 2, 0]
    s12 = r[..., 1, 2] + r[..., 2, 1]
    s = s.squeeze(-1)
    q_all = torch.stack(
        (
            torch.stack((s / 4, d21 / s, d02 / s, d10 / s), -1),
            torch.stack((d21 / s, s / 4, s01 / s, s02 / s), -1),
            torch.stack((d02 / s, s01 / s, s / 4, s12 / s), -1),
            torch.stack((d10 / s, s02 / s, s12 / s, s / 4), -1),
        ),
        dim=-2,
    )
    q = q_all.gather(-2, k.unsqueeze(-1).expand(k.shape[:-1] + (1, 4))).squeeze(-2)
    q = torch.where(q[..., :1] < 0, -q, q)
    return quat_normalize(q)


def quat_from_axis_angle(axis: Tensor, angle: Tensor) -> Tensor:
    """Quaternion of a rotation by ``angle`` rad about unit ``axis``. axis: (..., 3); angle: (...)."""
    half = 0.5 * angle
    return torch.cat((torch.cos(half).unsqueeze(-1), axis * torch.sin(half).unsqueeze(-1)), dim=-1)


def quat_from_euler(roll: Tensor, pitch: Tensor, yaw: Tensor) -> Tensor:
    """Quaternion of ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``; angles in rad, any matching shapes."""
    cr, sr = torch.cos(roll * 0.5), torch.sin(roll * 0.5)
    cp, sp = torch.cos(pitch * 0.5), torch.sin(pitch * 0.5)
    cy, sy = torch.cos(yaw * 0.5), torch.sin(yaw * 0.5)
    return torch.stack(
        (
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        ),
        dim=-1,
    )


def quat_to_euler(q: Tensor) -> Tensor:
    """(roll, pitch, yaw) in rad of unit quaternions, inverse of :func:`quat_from_euler`. Returns (..., 3)."""
    w, x, y, z = q.unbind(-1)
    roll = torch.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = torch.asin((2 * (w * y - z * x)).clamp(-1.0, 1.0))
    yaw = torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return torch.stack((roll, pitch, yaw), dim=-1)


def rot_x(angle: Tensor) -> Tensor:
    """Quaternion of a rotation about x by ``angle`` rad. Returns (..., 4)."""
    z = torch.zeros_like(angle)
    return quat_from_euler(angle, z, z)


def rot_y(angle: Tensor) -> Tensor:
    """Quaternion of a rotation about y by ``angle`` rad. Returns (..., 4)."""
    z = torch.zeros_like(angle)
    return quat_from_euler(z, angle, z)


def rot_z(angle: Tensor) -> Tensor:
    """Quaternion of a rotation about z by ``angle`` rad. Returns (..., 4)."""
    z = torch.zeros_like(angle)
    return quat_from_euler(z, z, angle)
