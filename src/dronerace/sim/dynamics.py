"""Rigid-body dynamics with body drag, and its integrators (semi-implicit Euler, RK4).

p' = v,  q' = 1/2 q (x) (0, w),  v' = g_w + R(q) (f_a + f_d) / m,
w' = J^-1 (tau_a + tau_d - w x J w)   (paper eq. 1; frames as in :mod:`dronerace.sim.frames`).
The actuator wrench (f_a, tau_a) is held constant over a substep; drag is re-evaluated from the
state wherever the integrator evaluates the derivatives.

Vectors are tuples of (N,) columns (``V3``, quaternions ``Q4`` as (w, x, y, z)): written this way,
torch.compile fuses a whole env step into loops over envs vectorized along N (with (N, 3)
tensors it vectorizes along the 3 components instead, several times slower).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.sim.config import SimCfg

V3 = tuple[Tensor, Tensor, Tensor]
"""x, y, z columns, each (N,)."""
Q4 = tuple[Tensor, Tensor, Tensor, Tensor]
"""w, x, y, z columns of a quaternion, each (N,)."""
State = tuple[V3, Q4, V3, V3]
"""(pos_w, quat_w, vel_w, ang_vel_b)."""


@dataclass(frozen=True)
class DynamicsConsts:
    """Rigid-body and drag constants resolved once from the config (plain floats)."""

    gravity: float
    """m/s^2, along world -z."""
    drag_quad_t: tuple[float, float, float]
    """kg/m, 1/2 rho A_t C0 per body axis."""
    drag_lin_t: tuple[float, float, float]
    """kg/s, 1/2 rho A_t C1 per body axis."""
    drag_quad_r: tuple[float, float, float]
    """kg m^2, 1/2 rho A_r C2 per body axis."""
    drag_lin_r: tuple[float, float, float]
    """kg m^2/s, 1/2 rho A_r C3 per body axis."""
    dt: float
    """s, substep."""

    @classmethod
    def create(cls, cfg: SimCfg) -> DynamicsConsts:
        """Resolve the dynamics constants of ``cfg``."""
        d = cfg.drag

        def coef(area: tuple[float, ...], c: tuple[float, ...]) -> tuple[float, ...]:
            return tuple(0.5 * d.air_density * a * ci for a, ci in zip(area, c))

        return cls(gravity=cfg.gravity, drag_quad_t=coef(d.area_trans, d.c0), drag_lin_t=coef(d.area_trans, d.c1),
                   drag_quad_r=coef(d.area_rot, d.c2), drag_lin_r=coef(d.area_rot, d.c3), dt=cfg.dt)


def cross(a: V3, b: V3) -> V3:
    """a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def rotate(q: Q4, v: V3, inverse: bool = False) -> V3:
    """R(q) v (or R(q)^T v with ``inverse``) for unit quaternions q (w, x, y, z)."""
    u = (-q[1], -q[2], -q[3]) if inverse else (q[1], q[2], q[3])
    t = tuple(2.0 * c for c in cross(u, v))
    ut = cross(u, t)
    return tuple(vi + q[0] * ti + ci for vi, ti, ci in zip(v, t, ut))


def body_drag(vel_b: V3, ang_vel_b: V3, k: DynamicsConsts) -> tuple[V3, V3]:
    """Translational and rotational drag, quadratic terms keeping the sign of the velocity.

    The areas are per axis, so the sign flip between FLU and FRD commutes with the model.

    Args:
        vel_b: 3 x (N,) m/s, body frame (FLU).
        ang_vel_b: 3 x (N,) rad/s, body frame (FLU).

    Returns:
        force_b: 3 x (N,) N, body frame (FLU).
        torque_b: 3 x (N,) N m, body frame (FLU).
    """
    def drag(x: Tensor, quad: float, lin: float) -> Tensor:
        return -(quad * x * x.abs() + lin * x)

    force = tuple(drag(x, a, b) for x, a, b in zip(vel_b, k.drag_quad_t, k.drag_lin_t))
    torque = tuple(drag(x, a, b) for x, a, b in zip(ang_vel_b, k.drag_quad_r, k.drag_lin_r))
    return force, torque


def quat_rate(q: Q4, w: V3) -> Q4:
    """Quaternion derivative 1/2 q (x) (0, w); q body -> world, w rad/s body (FLU). Returns 1/s."""
    qw, qx, qy, qz = q
    wx, wy, wz = w
    return (0.5 * (-qx * wx - qy * wy - qz * wz), 0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy + qz * wx - qx * wz), 0.5 * (qw * wz + qx * wy - qy * wx))


def accelerations(q: Q4, vel_w: V3, ang_vel_b: V3, force_b: V3, torque_b: V3, mass: Tensor,
                  inertia: V3, k: DynamicsConsts) -> tuple[V3, V3]:
    """Linear and angular accelerations under the actuator wrench plus drag.

    Args:
        q: 4 x (N,) (w, x, y, z), body -> world.
        vel_w: 3 x (N,) m/s, world frame.
        ang_vel_b: 3 x (N,) rad/s, body frame (FLU).
        force_b: 3 x (N,) N, actuator force, body frame (FLU).
        torque_b: 3 x (N,) N m, actuator torque, body frame (FLU).
        mass: (N,) kg.
        inertia: 3 x (N,) kg m^2, diagonal.

    Returns:
        acc_w: 3 x (N,) m/s^2, world frame.
        ang_acc_b: 3 x (N,) rad/s^2, body frame (FLU).
    """
    drag_f, drag_t = body_drag(rotate(q, vel_w, inverse=True), ang_vel_b, k)
    f_w = rotate(q, tuple(f + d for f, d in zip(force_b, drag_f)))
    acc_w = (f_w[0] / mass, f_w[1] / mass, f_w[2] / mass - k.gravity)
    gyro = cross(ang_vel_b, tuple(j * w for j, w in zip(inertia, ang_vel_b)))
    ang_acc_b = tuple((t + d - g) / j for t, d, g, j in zip(torque_b, drag_t, gyro, inertia))
    return acc_w, ang_acc_b


def normalize(q: Q4) -> Q4:
    """Unit quaternion."""
    inv = torch.rsqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return tuple(c * inv for c in q)


def euler_step(pos_w: V3, q: Q4, vel_w: V3, ang_vel_b: V3, force_b: V3, torque_b: V3, mass: Tensor,
               inertia: V3, k: DynamicsConsts) -> State:
    """Semi-implicit Euler: new velocities first, then position and attitude with them; q renormalized.

    Shapes and frames as in :func:`accelerations`; returns (pos_w, quat_w, vel_w, ang_vel_b).
    """
    acc_w, ang_acc_b = accelerations(q, vel_w, ang_vel_b, force_b, torque_b, mass, inertia, k)
    vel_w = tuple(v + k.dt * a for v, a in zip(vel_w, acc_w))
    ang_vel_b = tuple(w + k.dt * a for w, a in zip(ang_vel_b, ang_acc_b))
    pos_w = tuple(p + k.dt * v for p, v in zip(pos_w, vel_w))
    q = normalize(tuple(c + k.dt * d for c, d in zip(q, quat_rate(q, ang_vel_b))))
    return pos_w, q, vel_w, ang_vel_b


def rk4_step(pos_w: V3, q: Q4, vel_w: V3, ang_vel_b: V3, force_b: V3, torque_b: V3, mass: Tensor,
             inertia: V3, k: DynamicsConsts) -> State:
    """Classical RK4 on (p, q, v, w) with the actuator wrench held; q renormalized at the end.

    Shapes and frames as in :func:`accelerations`; returns (pos_w, quat_w, vel_w, ang_vel_b).
    """
    def deriv(y: State) -> State:
        acc, ang_acc = accelerations(y[1], y[2], y[3], force_b, torque_b, mass, inertia, k)
        return y[2], quat_rate(y[1], y[3]), acc, ang_acc

    def axpy(y: State, h: float, d: State) -> State:
        return tuple(tuple(a + h * b for a, b in zip(yi, di)) for yi, di in zip(y, d))

    h = k.dt
    y0 = (pos_w, q, vel_w, ang_vel_b)
    k1 = deriv(y0)
    k2 = deriv(axpy(y0, 0.5 * h, k1))
    k3 = deriv(axpy(y0, 0.5 * h, k2))
    k4 = deriv(axpy(y0, h, k3))
    out = tuple(tuple(yc + (h / 6.0) * (a + 2.0 * b + 2.0 * c + d) for yc, a, b, c, d in zip(*parts))
                for parts in zip(y0, k1, k2, k3, k4))
    return out[0], normalize(out[1]), out[2], out[3]
