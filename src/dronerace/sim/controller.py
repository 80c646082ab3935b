"""Betaflight-style rate controller: stick rate curve, PID on FRD body rates, Quad-X mixer.

Pipeline per 250 Hz step (original-system.md section 4): rate curve -> PID (I on the error sum,
D on the measurement through a first-order LPF, one-step lag) -> sum clamp and scaling ->
mixer -> RPY range normalization -> throttle (T+1)/2 -> thrust linearization step 1 ->
airmode (LEGACY) clamp -> combine -> thrust linearization step 2 -> idle offset.
Everything here is FRD (see :mod:`dronerace.sim.frames`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.sim.config import RotorCfg, SimCfg
from dronerace.sim.rotors import hover_rpm, rotor_positions_frd

DT_REF = 0.004
"""s, the step the original's I gains are tuned for: the error sum is scaled by dt / DT_REF."""

_BISECT_ITERS = 60


Cols3 = tuple[Tensor, Tensor, Tensor]
"""Three (N,) columns of one per-axis quantity (roll, pitch, yaw): the step works on columns so
that torch.compile fuses it into loops over envs, vectorized along N."""

Cols4 = tuple[Tensor, Tensor, Tensor, Tensor]
"""Four (N,) columns of one per-rotor quantity, rotors 0..3."""


@dataclass(frozen=True)
class ControllerConsts:
    """Controller constants resolved once from the config (plain floats, baked into compiled code)."""

    center: tuple[float, float, float]
    """rad/s, rate-curve centre sensitivity (roll, pitch, yaw)."""
    span: tuple[float, float, float]
    """rad/s, max rate minus centre sensitivity."""
    expo: tuple[float, float, float]
    """Rate-curve expo."""
    kp: tuple[float, float, float]
    """Proportional gains."""
    ki: tuple[float, float, float]
    """Integral gains (per 4 ms step)."""
    kd: tuple[float, float, float]
    """Derivative gains."""
    mix: tuple[tuple[float, float, float, float], ...]
    """(3, 4) mixer rows (roll, pitch, yaw): rotor i gets ``sum_j mix[j][i] * pid_j``."""
    dt: float
    """s, controller step."""
    i_scale: float
    """dt / DT_REF: 1.0 at 250 Hz, so the sum is the original's plain per-step sum."""
    i_limit: float
    """Clamp of the error sum."""
    d_alpha: float
    """D low-pass factor 1 / (1 + 1 / (2 pi f dt))."""
    pid_limit: float
    """Clamp of the PID sum."""
    mixer_scale: float
    """Divisor from PID sum to mixer units."""
    lin_gain: float
    """Thrust linearization gain G."""
    c_comp: float
    """Linearization step 1 constant c = G - G^2/2 (:func:`throttle_curve`)."""
    idle: float
    """Motor command at zero output."""

    @classmethod
    def create(cls, cfg: SimCfg) -> ControllerConsts:
        """Resolve the controller constants of ``cfg``."""
        c = cfg.controller
        pos = rotor_positions_frd(cfg.body)
        s = max(max(abs(x), abs(y)) for x, y in pos)
        # Per rotor: roll -y/s, pitch +x/s, yaw -zeta (Betaflight Quad-X in FRD).
        mix = (tuple(-y / s for _, y in pos), tuple(x / s for x, _ in pos),
               tuple(-d for d in cfg.rotors.directions))
        deg = math.pi / 180.0
        return cls(
            center=tuple(v * deg for v in c.center_rate_dps),
            span=tuple((m - v) * deg for v, m in zip(c.center_rate_dps, c.max_rate_dps)),
            expo=c.expo, kp=c.kp, ki=c.ki, kd=c.kd, mix=mix,
            dt=cfg.dt, i_scale=cfg.dt / DT_REF, i_limit=c.iterm_limit,
            d_alpha=1.0 / (1.0 + 1.0 / (2.0 * math.pi * c.d_lpf_hz * cfg.dt)),
            pid_limit=c.pid_sum_limit, mixer_scale=c.mixer_scale,
            lin_gain=c.thrust_linearization, c_comp=linearization_comp(c.thrust_linearization), idle=c.idle,
        )


def rate_curve(sticks: Cols3, k: ControllerConsts) -> Cols3:
    """Desired body rates of stick inputs: ``sgn(x) [c|x| + (m - c)((1 - g) x^2 + g x^6)]``.

    Args:
        sticks: 3 x (N,) roll, pitch, yaw stick (A, E, R) in [-1, 1].

    Returns:
        3 x (N,) rad/s, FRD (roll, pitch = nose up, yaw = nose right).
    """
    def axis(x: Tensor, c: float, span: float, g: float) -> Tensor:
        a = x.abs()
        a2 = a * a
        shape = a2 if g == 0.0 else (1.0 - g) * a2 + g * a2 * a2 * a2
        return (c * a + span * shape).copysign(x)

    return tuple(axis(x, c, sp, g) for x, c, sp, g in zip(sticks, k.center, k.span, k.expo))


def stick_for_rate(rate: Cols3, k: ControllerConsts) -> Cols3:
    """Inverse of :func:`rate_curve` by bisection (the curve is monotonic); clamped to [-1, 1].

    Args:
        rate: 3 x (N,) rad/s, FRD.

    Returns:
        3 x (N,) stick values in [-1, 1].
    """
    target = tuple(r.abs() for r in rate)
    lo = tuple(torch.zeros_like(t) for t in target)
    hi = tuple(torch.ones_like(t) for t in target)
    for _ in range(_BISECT_ITERS):
        mid = tuple(0.5 * (a + b) for a, b in zip(lo, hi))
        above = tuple(c > t for c, t in zip(rate_curve(mid, k), target))
        hi = tuple(m.where(ab, h) for m, ab, h in zip(mid, above, hi))
        lo = tuple(lo_i.where(ab, m) for lo_i, ab, m in zip(lo, above, mid))
    return tuple((0.5 * (a + b)).copysign(r) for a, b, r in zip(lo, hi, rate))


def linearization_comp(gain: float) -> float:
    """The step-1 constant c = G - G^2/2 of the thrust linearization of gain G."""
    return gain - 0.5 * gain * gain


def throttle_curve(throttle_stick: Tensor, k: ControllerConsts) -> Tensor:
    """Throttle after (T + 1) / 2 and thrust linearization step 1 ``t / (1 + c (1 - t)^2)``, c = G - G^2/2.

    Args:
        throttle_stick: (N,) T in [-1, 1].

    Returns:
        (N,) in [0, 1].
    """
    t = 0.5 * (throttle_stick + 1.0)
    return t / (1.0 + k.c_comp * (1.0 - t) * (1.0 - t))


def pid(rate_sp: Cols3, rate: Cols3, i_term: Cols3, prev_rate: Cols3, d_filt: Cols3,
        k: ControllerConsts) -> tuple[Cols3, Cols3, Cols3]:
    """One PID update per axis, scaled to mixer units.

    Args:
        rate_sp: 3 x (N,) rad/s, FRD, desired rates.
        rate: 3 x (N,) rad/s, FRD, measured rates.
        i_term: 3 x (N,) rad/s x steps, error sum so far.
        prev_rate: 3 x (N,) rad/s, FRD, measured rates of the previous step.
        d_filt: 3 x (N,) rad/s^2, filtered derivative so far.

    Returns:
        out: 3 x (N,) PID sum clamped to +-pid_limit and divided by mixer_scale.
        i_term: 3 x (N,) updated error sum (this step's error included).
        d_filt: 3 x (N,) updated filtered derivative (used from the next step on).
    """
    out, i_new, d_new = [], [], []
    for j in range(3):
        err = rate_sp[j] - rate[j]
        i_j = (i_term[j] + k.i_scale * err).clamp(-k.i_limit, k.i_limit)
        # D acts on the measurement and uses the filter output from before this update (one-step lag).
        total = k.kp[j] * err + k.ki[j] * i_j - k.kd[j] * d_filt[j]
        out.append(total.clamp(-k.pid_limit, k.pid_limit) / k.mixer_scale)
        i_new.append(i_j)
        d_new.append(d_filt[j] + k.d_alpha * ((rate[j] - prev_rate[j]) / k.dt - d_filt[j]))
    return tuple(out), tuple(i_new), tuple(d_new)


def mix(pid_out: Cols3, throttle: Tensor, k: ControllerConsts) -> Cols4:
    """Quad-X mixer with RPY range normalization, LEGACY airmode and output shaping.

    Args:
        pid_out: 3 x (N,) roll, pitch, yaw outputs in mixer units.
        throttle: (N,) output of :func:`throttle_curve`, in [0, 1].

    Returns:
        4 x (N,) motor commands in [idle, 1].
    """
    r, p, y = pid_out
    u_rpy = [k.mix[0][i] * r + k.mix[1][i] * p + k.mix[2][i] * y for i in range(4)]
    hi = torch.maximum(torch.maximum(u_rpy[0], u_rpy[1]), torch.maximum(u_rpy[2], u_rpy[3]))
    lo = torch.minimum(torch.minimum(u_rpy[0], u_rpy[1]), torch.minimum(u_rpy[2], u_rpy[3]))
    scale = 1.0 / (hi - lo).clamp_min(1.0)
    # Airmode: move the throttle so that every rotor keeps the full RPY authority inside [0, 1].
    thr = torch.minimum(torch.maximum(throttle, -lo * scale), 1.0 - hi * scale)
    out = []
    for u_i in u_rpy:
        u = u_i * scale + thr
        u = u * (1.0 + k.lin_gain * (1.0 - u) * (1.0 - u))
        out.append(k.idle + (1.0 - k.idle) * u)
    return tuple(out)


def hover_throttle(cfg: SimCfg, mass: float | None = None) -> float:
    """Throttle stick T in [-1, 1] whose motor commands hold the nominal drone in level hover.

    Inverts the chain thrust -> RPM -> motor command -> idle -> linearization 2 -> 1 -> (T+1)/2
    with zero RPY output. ``mass`` (kg) defaults to ``cfg.body.mass``.
    """
    m = cfg.body.mass if mass is None else mass
    c = cfg.controller
    rpm = hover_rpm(m * cfg.gravity / 4.0, cfg.rotors)
    cmd = _solve_increasing(lambda u: _steady(u, cfg.rotors), rpm)
    u = (cmd - c.idle) / (1.0 - c.idle)
    g = c.thrust_linearization
    thr = _solve_increasing(lambda x: x * (1.0 + g * (1.0 - x) ** 2), u)
    c_comp = linearization_comp(g)
    t = _solve_increasing(lambda x: x / (1.0 + c_comp * (1.0 - x) ** 2), thr)
    return 2.0 * t - 1.0


def _steady(u: float, cfg: RotorCfg) -> float:
    return (cfg.rpm_coef_quad * u + cfg.rpm_coef_lin) * u


def _solve_increasing(fn: Callable[[float], float], y: float) -> float:
    """x in [0, 1] with fn(x) = y for a function increasing on [0, 1] (clamped at the ends)."""
    lo, hi = 0.0, 1.0
    for _ in range(_BISECT_ITERS):
        mid = 0.5 * (lo + hi)
        if fn(mid) > y:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)
