"""``dronerace fly --track NAME --policy P``: fly a track in the env and summarize the flight.

This layer knows only the scripted pilot; the command line resolves other policy strings
(checkpoints) in the evaluation layer and hands a callable and its env config down.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import torch
from torch import Tensor

from dronerace.env.config import EnvCfg, InitCfg, Mode, load_env_cfg
from dronerace.env.observations import gather_waypoint
from dronerace.env.racing_env import RacingEnv
from dronerace.env.scripted import PursuitCfg, PursuitPilot
from dronerace.errors import DroneraceError
from dronerace.world.tracks import load_track

POLICIES = ("scripted",)
"""Policies ``fly_track`` knows by name; others come as a callable (``act``)."""
Act = Callable[[RacingEnv, object], Tensor]
"""(env, observation TensorDict) -> (N, 4) AETR actions."""
MAX_FLIGHT_S = 120.0
"""s: a flight that neither finishes nor crashes ends after this long (timeout)."""

CALM_INIT = replace(InitCfg(), along_line=(0.0, 0.0), lateral_max=0.0, line_attitude_prob=1.0, roll_max=0.0,
                    lin_vel_max=0.0, ang_vel_max=0.0, aer_max=0.0, throttle=(-1.0, -1.0))
"""Spawn at waypoint 0, level along the first segment, at rest (a repeatable demo start)."""


@dataclass
class Flight:
    """One flown episode per env."""

    reason: list[str]
    """per env: how the episode ended (finish, collision, out_of_bounds, timeout, ...)."""
    gates_passed: Tensor
    """(N,) long: waypoints passed."""
    num_gates: int
    """waypoints to pass for a finish."""
    duration_s: Tensor
    """(N,) s: episode length."""
    max_speed: Tensor
    """(N,) m/s: highest speed at any physics substep."""
    path_w: Tensor
    """(1, T, 3) m, world frame: env 0's position after each physics substep of its episode."""


def track_cfg(track: str, obstacles: bool = True, camera: bool = False, base: EnvCfg | None = None) -> EnvCfg:
    """An env config for flying ``track`` once from a calm start (no time limit to speak of).

    ``base``: the env config a policy was trained with (its camera is kept); default the state preset
    with the camera set by ``camera``.
    """
    cfg = base if base is not None else load_env_cfg("state")
    steps = int(MAX_FLIGHT_S / (cfg.sim.dt * cfg.sim.substeps))
    episode = replace(cfg.episode, mode=Mode.TRACK, track=track, obstacles=obstacles, max_steps=steps)
    cfg = replace(cfg, episode=episode, init=CALM_INIT, randomize_dynamics=False,
                  sim=replace(cfg.sim, compile=False))
    return cfg if base is not None else replace(cfg, obs=replace(cfg.obs, camera=camera))


def fly_scripted(cfg: EnvCfg, num_envs: int = 1, device: str = "cpu", seed: int = 0,
                 pilot_cfg: PursuitCfg | None = None) -> Flight:
    """Fly one episode per env with the scripted pursuit pilot (an env stops counting once it ends)."""
    pilot = PursuitPilot(cfg.sim, pilot_cfg or PursuitCfg(), torch.device(device))

    def act(env: RacingEnv, obs: object) -> Tensor:
        s = env.quad.state
        aim = gather_waypoint(env.world.waypoints.pos_w, env.target.clamp(max=env.num_tracked))
        return pilot.actions(s.pos_w, s.vel_w, s.quat_w, aim)

    return fly(cfg, act, num_envs, device, seed)


def fly(cfg: EnvCfg, act: Act, num_envs: int = 1, device: str = "cpu", seed: int = 0) -> Flight:
    """Fly one episode per env with ``act`` (an env stops counting once it ends)."""
    env = RacingEnv(cfg, num_envs, device, seed)
    obs = env.get_observations()
    active = torch.ones(num_envs, dtype=torch.bool, device=env.device)
    passed = torch.zeros(num_envs, dtype=torch.long, device=env.device)
    steps = torch.zeros(num_envs, dtype=torch.long, device=env.device)
    max_speed = torch.zeros(num_envs, device=env.device)
    reason = torch.zeros(num_envs, dtype=torch.long, device=env.device)
    path = []
    for _ in range(cfg.episode.max_steps):
        with torch.inference_mode():
            obs, _, done, _ = env.step(act(env, obs))
        trace, flags = env.last_trace, env.last_terminations.as_dict()
        path.append(trace.pos_w[0])
        max_speed = torch.where(active, torch.maximum(max_speed, trace.vel_w.norm(dim=-1).amax(dim=1)), max_speed)
        passed += torch.where(active, env.last_passed, 0)
        steps += active.long()
        reason = torch.where(active & done, torch.stack(list(flags.values()), -1).float().argmax(-1), reason)
        active &= ~done
        if not bool(active.any()):
            break
    env.close()
    names = list(flags)  # every env has ended: the last step of max_steps times out the rest
    return Flight(reason=[names[i] for i in reason.tolist()],
                  gates_passed=passed, num_gates=env.num_tracked - 1,
                  duration_s=steps.float() * cfg.sim.dt * cfg.sim.substeps, max_speed=max_speed,
                  path_w=torch.stack(path, 0).reshape(1, -1, 3)[:, : int(steps[0]) * cfg.sim.substeps])


def fly_track(track: str, policy: str, plot_path: Path | None, device: str, seed: int,
              act: Act | None = None, base: EnvCfg | None = None) -> str:
    """Fly ``track`` (a shipped name or a track YAML) with ``policy`` and return a printable summary.

    Args:
        policy: ``scripted``, or the label of ``act``.
        act: the policy as a callable (the command line builds it from a checkpoint); None for scripted.
        base: the env config ``act`` was trained with (camera, observation settings).
    """
    if act is None and policy not in POLICIES:
        raise DroneraceError(f"unknown policy {policy!r}; available: {', '.join(POLICIES)}")
    load_track(track)  # a clear DroneraceError for an unknown track before any work
    cfg = track_cfg(track, base=base)
    flight = fly_scripted(cfg, 1, device, seed) if act is None else fly(cfg, act, 1, device, seed)
    if plot_path is not None:
        _plot(cfg, flight, Path(plot_path), device)
    finished = flight.reason[0] == "finish"
    lines = [
        f"track {track} with the {policy} policy: {'finished' if finished else 'did not finish'} "
        f"({flight.reason[0]})",
        f"gates passed: {int(flight.gates_passed[0])} of {flight.num_gates}",
        f"lap time: {float(flight.duration_s[0]):.2f} s" if finished
        else f"flight time: {float(flight.duration_s[0]):.2f} s",
        f"max speed: {float(flight.max_speed[0]):.2f} m/s",
    ]
    if plot_path is not None:
        lines.append(f"plot: {plot_path}")
    return "\n".join(lines)


def _plot(cfg: EnvCfg, flight: Flight, path: Path, device: str) -> None:
    """Top and side view of the flown path over the track (``world.plot.plot_world``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dronerace.world.plot import VIEWS, plot_world

    world = load_track(cfg.episode.track).to_world(1, device)
    xyz = flight.path_w[0].cpu()
    fig, axes = plt.subplots(1, 2, figsize=(14, 6))
    for ax, view in zip(axes, ("top", "side")):
        plot_world(ax, world, 0, view)
        i, j = VIEWS[view]
        ax.plot(xyz[:, i], xyz[:, j], lw=1.2, color="tab:blue", label="drone")
        ax.set_title(f"{cfg.episode.track}: {view} view")
    axes[0].legend(loc="best", fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
