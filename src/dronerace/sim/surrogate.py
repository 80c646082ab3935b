"""A differentiable surrogate of the quadrotor step: collective thrust and body rates, each a first-order lag.

The real step (:mod:`dronerace.sim.pipeline`) runs the rate controller's PID, clamps, airmode and
mixer at every substep; their clamps and maxima zero or break the gradient of the flown state
with respect to the sticks. The surrogate keeps only what the sticks mean to the airframe:

* body rates follow the rate curve's setpoint, ``w' = (w_sp - w) / tau_rate`` per axis;
* the collective thrust follows the throttle's steady thrust (throttle curve, thrust
  linearization, idle offset, steady RPM, thrust polynomial: the controller's own functions with
  zero roll/pitch/yaw output), ``T' = (T_ss - T) / tau_thrust``;
* the rigid body integrates like the real one (thrust along body z, gravity, body drag,
  semi-implicit Euler), in :data:`SUBSTEPS` substeps per policy step instead of the simulator's
  ten: the gradient needs no finer steps, and each substep costs as much backward as forward.

The time constants are fitted to the real step's response (``tests/sim/test_surrogate.py`` checks
them against the simulator). The learner forwards the real simulator and
takes the gradient through this model (a straight-through estimate, :mod:`dronerace.learn.analytic`).
Frames: world / FLU body, as :mod:`dronerace.sim.dynamics`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import torch
from torch import Tensor

from dronerace.sim.config import RotorCfg, SimCfg
from dronerace.sim.controller import ControllerConsts, rate_curve, throttle_curve
from dronerace.sim.dynamics import DynamicsConsts, body_drag, normalize, quat_rate, rotate
from dronerace.sim.rotors import steady_rpm, thrust

RATE_TAU = (0.025, 0.025, 0.012)
"""s, time constants of the roll, pitch and yaw rates: the real step reaches 63 % of a 0.3-stick
rate step after 24, 28 and 12 ms (nominal drone at hover)."""

SUBSTEPS = 2
"""Integration substeps per policy step (20 ms each at the 25 Hz policy rate)."""

THRUST_TAU = 0.04
"""s, time constant of the collective thrust: the rotor lag (33 ms) plus the one-substep delay of
its target; the real step covers 63 % of a throttle step in one 40 ms policy step."""


@dataclass(frozen=True)
class SurrogateConsts:
    """Constants of the surrogate, resolved once from a :class:`SimCfg`."""

    controller: ControllerConsts
    dynamics: DynamicsConsts
    rotors: RotorCfg
    """Steady RPM and thrust polynomials."""
    substeps: int
    """Integration substeps per policy step (:data:`SUBSTEPS`); the dynamics' dt is one of them."""
    rate_keep: tuple[float, float, float]
    """exp(-dt / tau_rate) per FLU axis (x, y, z)."""
    rate_mean: tuple[float, float, float]
    """Mean over a substep of a rate lag's remaining share: tau (1 - keep) / dt, per axis."""
    thrust_keep: float
    """exp(-dt / THRUST_TAU)."""
    thrust_mean: float
    """The same mean share of the thrust lag."""

    @classmethod
    def create(cls, cfg: SimCfg) -> SurrogateConsts:
        """The surrogate of ``cfg``'s drone, controller and substep."""
        dt = cfg.dt * cfg.substeps / SUBSTEPS

        def keep(tau: float) -> float:
            return math.exp(-dt / tau)

        def mean(tau: float) -> float:
            return tau * (1.0 - keep(tau)) / dt

        return cls(controller=ControllerConsts.create(cfg), dynamics=replace(DynamicsConsts.create(cfg), dt=dt),
                   rotors=cfg.rotors, substeps=SUBSTEPS, rate_keep=tuple(map(keep, RATE_TAU)),
                   rate_mean=tuple(map(mean, RATE_TAU)), thrust_keep=keep(THRUST_TAU), thrust_mean=mean(THRUST_TAU))


def collective_thrust(rotor_rpm: Tensor, thrust_scale: Tensor, k: SurrogateConsts) -> Tensor:
    """Total propeller thrust of the rotors' speeds.

    Args:
        rotor_rpm: (N, 4) RPM.
        thrust_scale: (N, 1) thrust multiplier (domain randomization).

    Returns:
        (N,) N, along body +z.
    """
    return (thrust(rotor_rpm, k.rotors) * thrust_scale).sum(-1)


def commanded(actions: Tensor, thrust_scale: Tensor, k: SurrogateConsts) -> tuple[Tensor, Tensor]:
    """What AETR sticks ask for: body-rate setpoints and the steady collective thrust.

    Args:
        actions: (N, 4) AETR; clamped to [-1, 1] as the simulator does.
        thrust_scale: (N, 1).

    Returns:
        rate_sp: (N, 3) rad/s, body frame (FLU).
        thrust_ss: (N,) N, the thrust the four rotors settle at with zero roll/pitch/yaw output.
    """
    a = actions.clamp(-1.0, 1.0).unbind(-1)
    roll, pitch, yaw = rate_curve((a[0], a[1], a[3]), k.controller)  # FRD
    c = k.controller
    u = throttle_curve(a[2], c)
    u = u * (1.0 + c.lin_gain * (1.0 - u) * (1.0 - u))
    cmd = c.idle + (1.0 - c.idle) * u
    thrust_ss = 4.0 * thrust(steady_rpm(cmd, k.rotors), k.rotors) * thrust_scale[:, 0]
    return torch.stack((roll, -pitch, -yaw), -1), thrust_ss


def surrogate_step(pos_w: Tensor, quat_w: Tensor, vel_w: Tensor, ang_vel_b: Tensor, thrust_n: Tensor,
                   actions: Tensor, mass: Tensor, thrust_scale: Tensor,
                   k: SurrogateConsts) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor]:
    """One policy step (``k.substeps`` substeps) of the surrogate, differentiable in every input.

    Args:
        pos_w: (N, 3) m, world frame.
        quat_w: (N, 4) (w, x, y, z), body -> world.
        vel_w: (N, 3) m/s, world frame.
        ang_vel_b: (N, 3) rad/s, body frame (FLU).
        thrust_n: (N,) N, collective thrust.
        actions: (N, 4) AETR, held for the step.
        mass: (N, 1) kg.
        thrust_scale: (N, 1).

    Returns:
        (pos_w, quat_w, vel_w, ang_vel_b, thrust_n) after the step, shapes as the inputs.
    """
    rate_sp, thrust_ss = commanded(actions, thrust_scale, k)
    sp = rate_sp.unbind(-1)
    p, q, v, w = pos_w.unbind(-1), quat_w.unbind(-1), vel_w.unbind(-1), ang_vel_b.unbind(-1)
    m, dk = mass[:, 0], k.dynamics
    f = thrust_n
    for _ in range(k.substeps):
        # the lags' means over the substep drive the body; their ends carry on (exact for the lags)
        w_mean = tuple(s + mean * (wi - s) for wi, s, mean in zip(w, sp, k.rate_mean))
        f_mean = thrust_ss + k.thrust_mean * (f - thrust_ss)
        w = tuple(s + keep * (wi - s) for wi, s, keep in zip(w, sp, k.rate_keep))
        f = thrust_ss + k.thrust_keep * (f - thrust_ss)
        drag_f, _ = body_drag(rotate(q, v, inverse=True), w_mean, dk)
        force_w = rotate(q, (drag_f[0], drag_f[1], f_mean + drag_f[2]))
        acc = (force_w[0] / m, force_w[1] / m, force_w[2] / m - dk.gravity)
        v_new = tuple(vi + dk.dt * ai for vi, ai in zip(v, acc))
        p = tuple(pi + 0.5 * dk.dt * (vi + vn) for pi, vi, vn in zip(p, v, v_new))  # trapezoid
        v = v_new
        q = normalize(tuple(c + dk.dt * d for c, d in zip(q, quat_rate(q, w_mean))))
    return torch.stack(p, -1), torch.stack(q, -1), torch.stack(v, -1), torch.stack(w, -1), f
