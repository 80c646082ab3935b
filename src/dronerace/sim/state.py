"""Batched simulator state, per-env physical parameters, and the per-step trace.

Frames and quaternion order: see :mod:`dronerace.sim.frames`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import torch
from torch import Tensor


@dataclass
class QuadState:
    """Everything that evolves during a flight; only :class:`Quadrotor` assigns into it."""

    pos_w: Tensor
    """(N, 3) m, world frame, centre of mass."""
    quat_w: Tensor
    """(N, 4) (w, x, y, z), body (FLU) -> world, unit norm."""
    vel_w: Tensor
    """(N, 3) m/s, world frame."""
    ang_vel_b: Tensor
    """(N, 3) rad/s, body frame (FLU)."""
    rotor_rpm: Tensor
    """(N, 4) RPM, rotor speeds, rotor order rear-right, front-right, rear-left, front-left."""
    rotor_rpm_target: Tensor
    """(N, 4) RPM, steady-state speed of the previous substep's command (the delayed lag target)."""
    i_term: Tensor
    """(N, 3) rad/s x steps, controller error sum, FRD (roll, pitch, yaw)."""
    prev_rate: Tensor
    """(N, 3) rad/s, measured body rate of the previous substep, FRD."""
    d_filt: Tensor
    """(N, 3) rad/s^2, low-passed derivative of the measured rate, FRD."""
    bad_action_count: Tensor
    """(N,) int64, env steps since the env's last reset whose action had a NaN/inf or |a| > 1."""

    @classmethod
    def create(cls, num_envs: int, device: torch.device) -> QuadState:
        """At rest at the origin, level, rotors stopped, controller cleared.

        Each (N, C) field is a transposed view of a contiguous (C, N) buffer: the step reads and
        writes whole per-component columns, which torch.compile vectorizes along N.
        """
        def z(width: int) -> Tensor:
            return torch.zeros(width, num_envs, device=device).T
        quat = z(4)
        quat[:, 0] = 1.0
        return cls(pos_w=z(3), quat_w=quat, vel_w=z(3), ang_vel_b=z(3), rotor_rpm=z(4),
                   rotor_rpm_target=z(4), i_term=z(3), prev_rate=z(3), d_filt=z(3),
                   bad_action_count=torch.zeros(num_envs, dtype=torch.int64, device=device))

    def as_tuple(self) -> tuple[Tensor, ...]:
        """The fields in declaration order (the step function's state arguments)."""
        return tuple(getattr(self, f.name) for f in fields(self))


@dataclass
class QuadParams:
    """Per-env physical parameters (nominal, or domain-randomized by ``Quadrotor.randomize_params``)."""

    mass: Tensor
    """(N, 1) kg."""
    inertia: Tensor
    """(N, 3) kg m^2, diagonal of the body inertia (FLU axes; the diagonal is the same in FRD)."""
    thrust_scale: Tensor
    """(N, 1) multiplier of the thrust polynomial."""
    alpha_up: Tensor
    """(N, 1) discrete lag factor exp(-dt / tau_up) while a rotor speeds up."""
    alpha_down: Tensor
    """(N, 1) discrete lag factor exp(-dt / tau_down) while a rotor slows down."""

    def as_tuple(self) -> tuple[Tensor, ...]:
        """The fields in declaration order (the step function's parameter arguments)."""
        return tuple(getattr(self, f.name) for f in fields(self))


@dataclass
class StepTrace:
    """What happened during one env step, substep by substep (S = substeps)."""

    pos_w: Tensor
    """(N, S, 3) m, world frame, after each substep."""
    quat_w: Tensor
    """(N, S, 4) (w, x, y, z), body -> world, after each substep."""
    vel_w: Tensor
    """(N, S, 3) m/s, world frame, after each substep."""
    ang_vel_b: Tensor
    """(N, S, 3) rad/s, body frame (FLU), after each substep."""
    motor_cmd: Tensor
    """(N, S, 4) motor commands in [idle, 1] computed at each substep."""
    prev_pos_w: Tensor
    """(N, 3) m, world frame, before the first substep."""
    prev_quat_w: Tensor
    """(N, 4) (w, x, y, z), body -> world, before the first substep."""
    rate_sp_b: Tensor
    """(N, 3) rad/s, body frame (FLU), body rates commanded by this step's action."""
