"""``dronerace fly --track NAME --policy P``: fly a track in the env and summarize the flight.

Only the scripted pilot is known by name here; the command line resolves other policy strings
(checkpoints) in the evaluation layer and hands a policy (``policy(obs) -> actions``) and its env
config over. The flight is the shared :func:`dronerace.env.rollout.rollout` loop; :func:`fly` is
also what examples and benchmarks use to fly a few episodes and read the outcome.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import torch
from torch import Tensor

from dronerace.app.plots import check_plot_path, save_png, track_views
from dronerace.cfg import show
from dronerace.env.config import EnvCfg, InitCfg, Mode, load_env_cfg
from dronerace.env.racing_env import RacingEnv
from dronerace.env.randomize import flown_world
from dronerace.env.rollout import Policy, rollout
from dronerace.env.scripted import SCRIPTED, ScriptedPolicy
from dronerace.env.terminations import Termination
from dronerace.errors import DroneraceError
from dronerace.world.tracks import load_track

MAX_FLIGHT_S = 120.0
"""s: a flight that neither finishes nor crashes ends after this long (timeout)."""
PLOT_DPI = 100
"""Resolution of the ``--plot`` PNG (dots per inch)."""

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
    steps = int(MAX_FLIGHT_S / cfg.sim.step_dt)
    episode = replace(cfg.episode, mode=Mode.TRACK, track=track, obstacles=obstacles, max_steps=steps)
    cfg = replace(cfg, episode=episode, init=CALM_INIT, randomize_dynamics=False,
                  sim=replace(cfg.sim, compile=False))
    return cfg if base is not None else replace(cfg, obs=replace(cfg.obs, camera=camera))


def fly(cfg: EnvCfg, policy: Policy | str = SCRIPTED, num_envs: int = 1, device: str = "cpu",
        seed: int = 0) -> Flight:
    """Fly one episode per env with ``policy`` (an env stops counting once it ends).

    Args:
        policy: ``policy(obs) -> (N, 4) actions`` (:data:`dronerace.env.rollout.Policy`), or
            ``"scripted"`` for the pursuit pilot bound to the flown env.
    """
    if isinstance(policy, str) and policy != SCRIPTED:
        raise DroneraceError(f"unknown policy {show(policy, 60)}; available: {SCRIPTED}")
    env = RacingEnv(cfg, num_envs, device, seed)
    act = ScriptedPolicy(env) if isinstance(policy, str) else policy
    active = torch.ones(num_envs, dtype=torch.bool, device=env.device)
    passed = torch.zeros(num_envs, dtype=torch.long, device=env.device)
    steps = torch.zeros(num_envs, dtype=torch.long, device=env.device)
    max_speed = torch.zeros(num_envs, device=env.device)
    reason = torch.full((num_envs,), int(Termination.RUNNING), device=env.device)
    path = []
    try:
        for step in rollout(env, act, 1, cfg.episode.max_steps):
            trace = step.info.trace
            path.append(trace.pos_w[0])
            max_speed = torch.where(active, torch.maximum(max_speed, trace.vel_w.norm(dim=-1).amax(dim=1)),
                                    max_speed)
            passed += torch.where(active, step.info.passed, 0)
            steps += active.long()
            reason = torch.where(active, step.info.termination, reason)
            active &= ~step.info.done
    finally:
        env.close()
    # every env has ended: the last step of max_steps times out the rest
    return Flight(reason=[Termination(i).name.lower() for i in reason.tolist()],
                  gates_passed=passed, num_gates=env.num_tracked - 1,
                  duration_s=steps.float() * cfg.sim.step_dt, max_speed=max_speed,
                  path_w=torch.stack(path, 0).reshape(1, -1, 3)[:, : int(steps[0]) * cfg.sim.substeps])


def fly_track(track: str, policy: str, plot_path: Path | None, device: str, seed: int,
              act: Policy | None = None, base: EnvCfg | None = None, obstacles: bool = True) -> str:
    """Fly ``track`` (a shipped name or a track YAML) with ``policy`` and return a printable summary.

    Args:
        policy: ``scripted``, or the label of ``act``.
        act: the policy (``policy(obs) -> actions``; the command line builds it from a checkpoint);
            None for scripted.
        base: the env config ``act`` was trained with (camera, observation settings).
        obstacles: False flies the track's gates only, its file's obstacles left out.
    """
    if act is None and policy != SCRIPTED:
        raise DroneraceError(f"unknown policy {show(policy, 60)}; available: {SCRIPTED}")
    load_track(track)  # a clear DroneraceError for an unknown track before any work
    if plot_path is not None:
        check_plot_path(Path(plot_path))
    cfg = track_cfg(track, obstacles=obstacles, base=base)
    flight = fly(cfg, SCRIPTED if act is None else act, 1, device, seed)
    if plot_path is not None:
        _plot(cfg, flight, Path(plot_path), device)
    finished = flight.reason[0] == "finish"
    lines = [
        f"track {track}{'' if obstacles else ' (gates only)'} with the {policy} policy: "
        f"{'finished' if finished else 'did not finish'} "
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
    """Top and side view of env 0's flown path over the track (:func:`dronerace.app.plots.track_views`)."""
    world = flown_world(cfg, 1, device)  # the obstacles flown (and mirror) as flown, not the file's all
    save_png(track_views(world, f"{cfg.episode.track}: {flight.reason[0]}", flight.path_w[0]), path, PLOT_DPI)
