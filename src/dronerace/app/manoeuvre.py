"""``dronerace fly`` without a track: a scripted manoeuvre of one simulated drone, summarized and plotted.

Take-off from rest on the ground, hover, a 360 deg roll, a 180 deg yaw turn, then hover until the
end. A scripted 25 Hz pilot (like a policy) sends AETR sticks: it tracks a reference attitude with
feed-forward rates plus attitude feedback, holds altitude with the throttle (through the inverse
throttle map) and holds position with small tilts. The rate loop, rotors and dynamics are the
simulator's.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import torch
from torch import Tensor

from dronerace.app.plots import check_plot_path, manoeuvre_figure, save_png
from dronerace.errors import DroneraceError
from dronerace.sim.config import RotorInit, SimCfg
from dronerace.sim.controller import ControllerConsts, hover_throttle, stick_for_rate
from dronerace.sim.device import resolve_device
from dronerace.sim.frames import quat_conj, quat_from_euler, quat_mul, quat_to_euler
from dronerace.sim.quadrotor import Quadrotor

MAX_DURATION_S = 600.0
"""s, longest manoeuvre accepted."""
PLOT_DPI = 110
"""Resolution of the ``--plot`` PNG (dots per inch)."""

PHASES = (("take-off", 0.0), ("hover", 1.5), ("roll", 2.5), ("recover", 3.1), ("yaw turn", 4.0), ("hover", 5.5))
"""(name, start time in s) of each part of the manoeuvre; the last lasts until the end."""

_ALT_M = 2.5            # m, hover altitude
_ROLL_RATE = 2 * math.pi / 0.6  # rad/s (600 deg/s), one full roll in the 0.6 s roll phase
_YAW_RATE = -math.pi / 1.5      # rad/s (FLU, i.e. nose right), half a turn in the 1.5 s yaw phase
_K_ATT = 6.0            # 1/s, attitude error -> rate command
_K_Z, _K_VZ = 4.0, 3.0  # 1/s^2, 1/s: altitude hold
_K_XY, _K_VXY = 0.8, 1.2  # 1/s^2, 1/s: position hold
_MAX_TILT = 0.35        # rad, position-hold tilt limit
_MIN_COS = 0.3          # below this tilt cosine the pilot cuts the throttle (inverted part of the roll)


def fly_manoeuvre(duration_s: float, plot_path: Path | None, device: str, seed: int) -> dict:
    """Fly the scripted manoeuvre on one env for ``duration_s`` and summarize it.

    Args:
        duration_s: s, in (0, 600].
        plot_path: where to save a PNG of position, rates vs commanded rates and motor
            commands; None for no plot.
        device: 'cpu', 'cuda' or 'cuda:N'.
        seed: seeds the simulator generator and draws the initial heading in [-pi, pi).

    Returns:
        Summary: final position and attitude, max speed, rate-tracking errors, altitude range,
        roll and yaw turned, motor-command statistics, phases reached.
    """
    duration_s = _check_duration(duration_s)
    dev = resolve_device(device)
    if plot_path is not None:
        plot_path = check_plot_path(Path(plot_path))
    cfg = replace(SimCfg(), floor_z=0.0, rotor_init=RotorInit.ZERO)
    gen = torch.Generator(device=dev).manual_seed(int(seed))
    quad = Quadrotor(cfg, 1, dev, gen)
    yaw0 = (torch.rand(1, generator=gen, device=dev).item() * 2.0 - 1.0) * math.pi
    zero = torch.zeros(1, 3, device=dev)
    quad.reset(torch.zeros(1, dtype=torch.int64, device=dev), zero,
               quat_from_euler(*torch.tensor([[0.0], [0.0], [yaw0]], device=dev)), zero, zero)
    log = _fly(quad, cfg, duration_s, yaw0)
    summary = _summarize(log, cfg, duration_s, quad, dev, seed)
    if plot_path is not None:
        _plot(log, plot_path)
        summary["plot_path"] = str(plot_path)
    return summary


def format_summary(summary: dict) -> str:
    """A few human-readable lines of a :func:`fly_manoeuvre` summary."""
    p = summary["final_pos_w"]
    rpy = summary["final_rpy_deg"]
    lines = [
        f"scripted manoeuvre: {summary['duration_s']:.2f} s on {summary['device']} "
        f"({summary['env_steps']} steps x {summary['substeps']} substeps); phases: {', '.join(summary['phases'])}",
        f"final position  [{p[0]:+.2f}, {p[1]:+.2f}, {p[2]:+.2f}] m, roll/pitch/yaw "
        f"[{rpy[0]:+.1f}, {rpy[1]:+.1f}, {rpy[2]:+.1f}] deg",
        f"altitude        {summary['min_altitude_m']:.2f} .. {summary['max_altitude_m']:.2f} m, "
        f"max speed {summary['max_speed_m_s']:.2f} m/s",
        f"turned          roll {summary['roll_turned_deg']:.0f} deg, yaw {summary['yaw_turned_deg']:.0f} deg",
        f"rate tracking   max error {summary['max_rate_error_rad_s']:.2f} rad/s, "
        f"rms {summary['rms_rate_error_rad_s']:.3f} rad/s",
        f"motor commands  mean {summary['mean_motor_cmd']:.3f}, max {summary['max_motor_cmd']:.3f}",
    ]
    if "plot_path" in summary:
        lines.append(f"plot            {summary['plot_path']}")
    return "\n".join(lines)


def _check_duration(duration_s: float) -> float:
    if isinstance(duration_s, bool) or not isinstance(duration_s, (int, float)) or not math.isfinite(duration_s):
        raise DroneraceError(f"duration must be a finite number of seconds, got {duration_s!r}")
    if not 0.0 < duration_s <= MAX_DURATION_S:
        raise DroneraceError(f"duration must be in (0, {MAX_DURATION_S:g}] s, got {duration_s:g}")
    return float(duration_s)


def _phase_at(t: float) -> str:
    name = PHASES[0][0]
    for phase, start in PHASES:
        if t >= start:
            name = phase
    return name


def _fly(quad: Quadrotor, cfg: SimCfg, duration_s: float, yaw0: float) -> dict[str, list]:
    """Run the pilot; returns per-substep logs (t, pos, rates, commanded rates, motor commands)."""
    dev = quad.device
    consts = ControllerConsts.create(cfg)
    step_dt = cfg.step_dt
    n_steps = max(1, round(duration_s / step_dt))
    roll_ref, yaw_ref, hold_xy = 0.0, yaw0, None
    log: dict[str, list] = {"t": [], "pos": [], "rate": [], "rate_sp": [], "cmd": [], "vel": [], "phase": []}
    for i in range(n_steps):
        t = i * step_dt
        phase = _phase_at(t)
        s = quad.state
        pos, vel = s.pos_w[0].tolist(), s.vel_w[0].tolist()
        ff = [0.0, 0.0, 0.0]
        if phase == "roll":
            ff[0] = _ROLL_RATE
        elif phase == "yaw turn":
            ff[2] = _YAW_RATE
        if hold_xy is None and phase == "hover":
            hold_xy = pos[:2]
        # Position hold by tilting (only when upright and not rolling), in the heading frame.
        tilt_r, tilt_p = 0.0, 0.0
        if hold_xy is not None and phase != "roll":
            ax = -_K_XY * (pos[0] - hold_xy[0]) - _K_VXY * vel[0]
            ay = -_K_XY * (pos[1] - hold_xy[1]) - _K_VXY * vel[1]
            c, sn = math.cos(yaw_ref), math.sin(yaw_ref)
            tilt_p = max(-_MAX_TILT, min(_MAX_TILT, (c * ax + sn * ay) / cfg.gravity))
            tilt_r = max(-_MAX_TILT, min(_MAX_TILT, -(-sn * ax + c * ay) / cfg.gravity))
        ref = quat_from_euler(*torch.tensor([[roll_ref + tilt_r], [tilt_p], [yaw_ref]], device=dev))
        rate_b = torch.tensor([ff], device=dev) + _K_ATT * _attitude_error_b(s.quat_w, ref)
        rate_frd = (rate_b[:, 0], -rate_b[:, 1], -rate_b[:, 2])
        sticks = [c.item() for c in stick_for_rate(rate_frd, consts)]
        throttle = _altitude_throttle(cfg, t, pos[2], vel[2], s.quat_w)
        action = torch.tensor([[sticks[0], sticks[1], throttle, sticks[2]]], device=dev)
        tr = quad.step(action)
        roll_ref += ff[0] * step_dt
        yaw_ref += ff[2] * step_dt
        sub_t = [t + (k + 1) * cfg.dt for k in range(cfg.substeps)]
        log["t"] += sub_t
        log["pos"] += tr.pos_w[0].tolist()
        log["vel"] += tr.vel_w[0].tolist()
        log["rate"] += tr.ang_vel_b[0].tolist()
        log["rate_sp"] += [tr.rate_sp_b[0].tolist()] * cfg.substeps
        log["cmd"] += tr.motor_cmd[0].tolist()
        log["phase"] += [phase] * cfg.substeps
    return log


def _attitude_error_b(quat_w: Tensor, ref_w: Tensor) -> Tensor:
    """(1, 3) rad, body frame (FLU): rotation vector (small-angle) from the attitude to the reference."""
    err = quat_mul(quat_conj(quat_w), ref_w)
    sign = torch.where(err[:, :1] < 0, -1.0, 1.0)
    return 2.0 * sign * err[:, 1:]


def _altitude_throttle(cfg: SimCfg, t: float, z: float, vz: float, quat_w: Tensor) -> float:
    """Throttle stick for a climb to the hover altitude, tilt-compensated; idle when steeply tilted."""
    ramp = min(1.0, t / PHASES[1][1])
    z_ref = _ALT_M * (3 * ramp ** 2 - 2 * ramp ** 3)  # smoothstep climb during take-off
    vz_ref = _ALT_M * 6 * ramp * (1 - ramp) / PHASES[1][1]
    acc = _K_Z * (z_ref - z) + _K_VZ * (vz_ref - vz)
    w, x, y, _ = quat_w[0].tolist()
    cos_tilt = 1.0 - 2.0 * (x * x + y * y)  # body z-axis . world z-axis
    if cos_tilt < _MIN_COS:
        return -1.0
    lift = max(0.0, cfg.gravity + acc) / cos_tilt  # m/s^2 of thrust wanted along body z
    return max(-1.0, min(1.0, hover_throttle(cfg, mass=cfg.body.mass * lift / cfg.gravity)))


def _summarize(log: dict[str, list], cfg: SimCfg, duration_s: float, quad: Quadrotor,
               dev: torch.device, seed: int) -> dict:
    pos = torch.tensor(log["pos"])
    vel = torch.tensor(log["vel"])
    rate = torch.tensor(log["rate"])
    rate_sp = torch.tensor(log["rate_sp"])
    cmd = torch.tensor(log["cmd"])
    err = (rate - rate_sp).norm(dim=-1)
    roll_mask = torch.tensor([p == "roll" or p == "recover" for p in log["phase"]])
    yaw_mask = torch.tensor([p == "yaw turn" for p in log["phase"]])
    phases = list(dict.fromkeys(log["phase"]))
    rpy = quat_to_euler(quad.state.quat_w[0].cpu())
    return {
        "duration_s": len(log["t"]) * cfg.dt,
        "device": str(dev),
        "seed": int(seed),
        "env_steps": len(log["t"]) // cfg.substeps,
        "substeps": cfg.substeps,
        "phases": phases,
        "final_pos_w": [round(v, 4) for v in pos[-1].tolist()],
        "final_rpy_deg": [round(math.degrees(v), 2) for v in rpy.tolist()],
        "max_speed_m_s": vel.norm(dim=-1).max().item(),
        "min_altitude_m": pos[:, 2].min().item(),
        "max_altitude_m": pos[:, 2].max().item(),
        "roll_turned_deg": math.degrees((rate[:, 0] * roll_mask).sum().item() * cfg.dt),
        "yaw_turned_deg": math.degrees(-(rate[:, 2] * yaw_mask).sum().item() * cfg.dt),
        "max_rate_error_rad_s": err.max().item(),
        "rms_rate_error_rad_s": err.square().mean().sqrt().item(),
        "mean_motor_cmd": cmd.mean().item(),
        "max_motor_cmd": cmd.max().item(),
        "bad_action_count": int(quad.bad_action_count[0].item()),
    }


def _plot(log: dict[str, list], path: Path) -> None:
    fig = manoeuvre_figure(log["t"], torch.tensor(log["pos"]), torch.tensor(log["rate"]), torch.tensor(log["rate_sp"]),
                           torch.tensor(log["cmd"]), [start for _, start in PHASES[1:]],
                           "scripted manoeuvre: " + " / ".join(dict.fromkeys(log["phase"])))
    save_png(fig, path, PLOT_DPI)
