"""The physics step, assembled once from the config into one pure function of tensors.

Per env step: sanitize the action, map sticks to rate setpoints and throttle, then per substep:
controller -> rotor lag -> propeller forces and torques + rotor reaction -> wrench -> integrate.
The function has no Python branch on config at run time (choices are closed over), no host
sync, and static shapes, so it runs eagerly or under ``torch.compile`` on any device.

Layout: inside the step every vector is a tuple of (N,) columns, and the state is stored
component-first (each (N, C) field is a view of a contiguous (C, N) buffer), so the compiled
step reads, computes and writes contiguous columns in loops vectorized along N (2x faster on
CPU than (N, 3) math, which inductor vectorizes along the 3 components).
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import Tensor

from dronerace.sim.config import Integrator, SimCfg
from dronerace.sim.controller import ControllerConsts, mix, pid, rate_curve, throttle_curve
from dronerace.sim.dynamics import V3, DynamicsConsts, euler_step, rk4_step
from dronerace.sim.rotors import drag_torque, lag_step, reaction_coef, rotor_positions_frd, steady_rpm, thrust

StepFn = Callable[..., tuple[Tensor, ...]]
"""``fn(actions, *QuadState.as_tuple(), *QuadParams.as_tuple())`` ->
(10 new QuadState fields, pos_w, quat_w, vel_w, ang_vel_b, motor_cmd traces, prev_pos_w,
prev_quat_w, rate_sp_b)."""


def make_step_fn(cfg: SimCfg, device: torch.device) -> StepFn:
    """Build the step function of ``cfg`` (constants are plain floats; ``device`` holds ``safe_action``)."""
    ck = ControllerConsts.create(cfg)
    dk = DynamicsConsts.create(cfg)
    rc = cfg.rotors
    safe = torch.tensor(cfg.safe_action, device=device)
    pos = rotor_positions_frd(cfg.body)
    # Body torque (FLU) from the rotors: r_i x f_i in FRD is (-y_i f, x_i f, 0), i.e. (-y_i f, -x_i f, 0)
    # in FLU; the FRD yaw torque -zeta_i q_i is +zeta_i q_i in FLU.
    roll_arm = tuple(-y for _, y in pos)
    pitch_arm = tuple(-x for x, _ in pos)
    spin = rc.directions
    reaction = reaction_coef(rc, cfg.dt)
    integrate = rk4_step if cfg.integrator is Integrator.RK4 else euler_step
    delayed = rc.extra_step_delay
    floor_z = cfg.floor_z
    substeps = cfg.substeps

    def step(actions: Tensor, pos_w: Tensor, quat_w: Tensor, vel_w: Tensor, ang_vel_b: Tensor, rpm: Tensor,
             rpm_target: Tensor, i_term: Tensor, prev_rate: Tensor, d_filt: Tensor, bad_count: Tensor,
             mass: Tensor, inertia: Tensor, thrust_scale: Tensor, alpha_up: Tensor,
             alpha_down: Tensor) -> tuple[Tensor, ...]:
        finite = actions.isfinite()
        bad = (~finite | (actions.abs() > 1.0)).any(dim=-1)
        act = torch.where(finite, actions.clamp(-1.0, 1.0), safe).unbind(-1)
        rate_sp = rate_curve((act[0], act[1], act[3]), ck)  # FRD
        thr = throttle_curve(act[2], ck)
        p, q, v, w = pos_w.unbind(-1), quat_w.unbind(-1), vel_w.unbind(-1), ang_vel_b.unbind(-1)
        omega, target = rpm.unbind(-1), rpm_target.unbind(-1)
        i_c, prev, d_c = i_term.unbind(-1), prev_rate.unbind(-1), d_filt.unbind(-1)
        m, inert, k_thrust = mass[:, 0], inertia.unbind(-1), thrust_scale[:, 0]
        a_up, a_down = alpha_up[:, 0], alpha_down[:, 0]
        zero = torch.zeros_like(m)
        trace: list[tuple[Tensor, ...]] = []
        for _ in range(substeps):
            rate = (w[0], -w[1], -w[2])  # FLU -> FRD
            out, i_c, d_c = pid(rate_sp, rate, i_c, prev, d_c, ck)
            prev = rate
            cmd = mix(out, thr, ck)
            steady = tuple(steady_rpm(c, rc) for c in cmd)
            d_rpm = tuple(lag_step(o, t, a_up, a_down) for o, t in zip(omega, target if delayed else steady))
            omega = tuple(o + d for o, d in zip(omega, d_rpm))
            target = steady
            f = tuple(thrust(o, rc) * k_thrust for o in omega)
            yaw = tuple(drag_torque(o, rc) + reaction * d for o, d in zip(omega, d_rpm))
            force_b = (zero, zero, f[0] + f[1] + f[2] + f[3])
            torque_b = (sum(a * fi for a, fi in zip(roll_arm, f)), sum(a * fi for a, fi in zip(pitch_arm, f)),
                        sum(z * yi for z, yi in zip(spin, yaw)))
            p, q, v, w = integrate(p, q, v, w, force_b, torque_b, m, inert, dk)
            if floor_z is not None:
                p, v = _rest_on_floor(p, v, floor_z)
            trace.append((*p, *q, *v, *w, *cmd))
        cols = [torch.stack(c, dim=0) for c in zip(*trace)]  # 17 x (S, N)
        return (_columns(p), _columns(q), _columns(v), _columns(w), _columns(omega), _columns(target),
                _columns(i_c), _columns(prev), _columns(d_c), bad_count + bad,
                _trace(cols[0:3]), _trace(cols[3:7]), _trace(cols[7:10]), _trace(cols[10:13]), _trace(cols[13:17]),
                pos_w, quat_w, _columns((rate_sp[0], -rate_sp[1], -rate_sp[2])))

    return step


def _columns(c: tuple[Tensor, ...]) -> Tensor:
    """C columns of (N,) -> an (N, C) view of a contiguous (C, N) buffer (component-first storage)."""
    return torch.stack(c, dim=0).T


def _trace(c: list[Tensor]) -> Tensor:
    """C columns of (S, N) -> an (N, S, C) view of a contiguous (C, S, N) buffer."""
    return torch.stack(c, dim=0).permute(2, 1, 0)


def _rest_on_floor(p: V3, v: V3, floor_z: float) -> tuple[V3, V3]:
    """Keep z >= floor_z and cancel the downward velocity of bodies that reached the floor."""
    below = p[2] < floor_z
    return (p[0], p[1], p[2].clamp_min(floor_z)), (v[0], v[1], torch.where(below, v[2].clamp_min(0.0), v[2]))
