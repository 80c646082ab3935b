"""Fly one case: build its env, run the policy until every env has flown its episodes, record.

Per env step the loop stays on the device: the record of the step is a handful of (N, S)
tensors; the host syncs are the env's own, the contact lookup of the envs that crashed in the
step (inside the world's collision query) and a completion check every :data:`CHECK_EVERY` steps.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import torch
from torch import Tensor

from dronerace.env.config import STRESS_INIT, EnvCfg, Mode
from dronerace.env.racing_env import RacingEnv
from dronerace.evaluate.metrics import (CRASH_GROUND, CRASH_NONE, SampleTable, Termination,
                                        crash_code_of_tag)
from dronerace.evaluate.clearance import body_clearance, step_centre_clearance
from dronerace.evaluate.policies import check_policy, resolve_policy
from dronerace.evaluate.recording import (EpisodeTable, Recorder, StepRecord, Trajectory, episode_index,
                                          split_episodes)
from dronerace.evaluate.replays import MAX_DEPTH_WIDTH, Replay, cut_replays
from dronerace.evaluate.suites import Case
from dronerace.world.collision import GROUND, collides_along
from dronerace.world.levels import load_level
from dronerace.world.world import World

CHECK_EVERY = 25
"""env steps between completion checks (1 s of flight at 25 Hz)."""
PLOTTED_LEVEL_TRACKS = 2
"""random tracks per level whose trajectories are kept for the figures."""


@dataclass
class CaseRollout:
    """What one case produced."""

    case: Case
    table: EpisodeTable
    samples: SampleTable
    trajectories: list[Trajectory]
    world: World
    """the plotted envs' worlds (on the CPU), in the order of ``plot_envs``."""
    plot_envs: list[int]
    step_dt: float
    """s per env step."""
    replays: list[Replay]
    """the recorded episodes (``record`` of :func:`fly_case`); suite, case and policy left empty."""


def case_env_cfg(base: EnvCfg, case: Case) -> EnvCfg:
    """The env config of a case: its level or track, the stress initialization, its time limit."""
    step_dt = base.sim.dt * base.sim.substeps
    episode = replace(base.episode, max_steps=max(1, round(case.timeout_s / step_dt)))
    cfg = replace(base, init=STRESS_INIT, randomize_dynamics=False)
    if case.level is not None:
        return replace(cfg, world=load_level(case.level), episode=replace(episode, mode=Mode.SEGMENT))
    return replace(cfg, episode=replace(episode, mode=Mode.TRACK, track=case.track, obstacles=case.obstacles))


def fly_case(case: Case, policy_spec: str, base: EnvCfg, device: str,
             on_progress: Callable[[int], None] = lambda n: None, record: int = 0) -> CaseRollout:
    """Fly every episode of ``case`` with the policy ``policy_spec``.

    Args:
        on_progress: called with the number of newly completed episodes (for a progress bar).
        record: episodes to keep for the replay viewer (see :mod:`dronerace.evaluate.replays`);
            0 keeps none and adds no work to the loop.
    """
    cfg = case_env_cfg(base, case)
    env = RacingEnv(cfg, case.num_envs, device, seed=case.seed)
    try:
        policy = resolve_policy(policy_spec, env, device)
        obs = env.get_observations()
        check_policy(policy, obs, case.num_envs)
        plot_envs = list(range(case.num_envs if case.level is None else min(PLOTTED_LEVEL_TRACKS, case.num_envs)))
        plot_idx = torch.tensor(plot_envs, device=env.device, dtype=torch.long)
        recorder = Recorder()
        gates = torch.zeros(case.num_envs, dtype=torch.long, device=env.device)
        ended = torch.zeros(case.num_envs, dtype=torch.long, device=env.device)
        reported = 0
        replayed = min(record, case.num_envs)  # replays lie on envs 0..replayed-1
        max_steps = case.episodes_per_env * cfg.episode.max_steps
        for t in range(max_steps):
            with torch.no_grad():
                depth = _depth_u8(obs, replayed)
                actions = policy(obs).clamp(-1.0, 1.0)
                obs, _, done, _ = env.step(actions)
            gates = gates + env.last_passed
            with torch.no_grad():
                step = _step_record(env, done, gates)
                if replayed:
                    step.actions, step.depth = actions[:replayed].clone(), depth
                recorder.record(step)
            gates = torch.where(done, 0, gates)
            ended += done.long()
            if (t + 1) % CHECK_EVERY == 0 or t + 1 == max_steps:
                complete = int(ended.clamp(max=case.episodes_per_env).sum())
                on_progress(complete - reported)
                reported = complete
                if complete == case.episodes:
                    break
        world = env.world.to("cpu")
    finally:
        env.close()
    rec = recorder.finish()
    episode_id, active = episode_index(rec.done, case.episodes_per_env)
    rec.clearance_body = body_clearance(world.scene, rec.pos_w, rec.quat_w, rec.clearance, episode_id, active)
    table, samples, trajs = split_episodes(rec, case.episodes_per_env, plot_idx.cpu())
    step_dt = cfg.sim.dt * cfg.sim.substeps
    replays = cut_replays(rec, table, case.episodes_per_env, world, step_dt, record) if replayed else []
    world = world.select(plot_idx.cpu())
    return CaseRollout(case, table, samples, trajs, world, plot_envs, step_dt, replays)


def _depth_u8(obs, count: int) -> Tensor | None:
    """(count, H', W') uint8 depth frames of envs 0..count-1, ``round(255 * depth)``, subsampled to
    at most :data:`MAX_DEPTH_WIDTH` px wide; None if there is no camera or nothing is recorded."""
    if not count or "depth" not in obs.keys():
        return None
    depth = obs["depth"][:count, 0]
    stride = -(-depth.shape[-1] // MAX_DEPTH_WIDTH)
    return (depth[:, ::stride, ::stride] * 255.0).round().clamp(0, 255).to(torch.uint8)


def _step_record(env: RacingEnv, done: Tensor, gates: Tensor) -> StepRecord:
    trace, terms = env.last_trace, env.last_terminations
    n = trace.pos_w.shape[0]
    scene = env.world.scene  # one track per env for the whole case: re-spawns keep it
    termination = torch.full((n,), int(Termination.TIMEOUT), device=env.device)
    for flag, code in ((terms.finish, Termination.FINISHED), (terms.collision, Termination.CRASHED),
                       (terms.out_of_bounds, Termination.OUT_OF_BOUNDS),
                       (terms.invalid_action, Termination.INVALID_ACTION)):
        termination = torch.where(flag, int(code), termination)
    crash_with, crash_substep = _crash_with(scene, trace, terms.collision)
    return StepRecord(
        speed=trace.vel_w.norm(dim=-1), ang_speed=trace.ang_vel_b.norm(dim=-1),
        motor_cmd=trace.motor_cmd.mean(dim=-1), clearance=step_centre_clearance(scene, trace.pos_w),
        pos_w=trace.pos_w, quat_w=trace.quat_w, done=done.clone(), termination=termination,
        crash_with=crash_with, crash_substep=crash_substep, gates_passed=gates.clone())


def _crash_with(scene, trace, collided: Tensor) -> tuple[Tensor, Tensor]:
    """What each env touched first and when.

    Returns:
        code: (N,) long crash code, ``CRASH_NONE`` where it did not collide.
        substep: (N,) long, substep 0..S-1 of the first contact, -1 where none.
    """
    out = torch.full_like(collided, CRASH_NONE, dtype=torch.long)
    substep = torch.full_like(collided, -1, dtype=torch.long)
    ids = collided.nonzero().squeeze(-1)
    if ids.numel():
        hit = collides_along(scene.select(ids), trace.pos_w[ids], trace.quat_w[ids], trace.prev_pos_w[ids],
                             trace.prev_quat_w[ids])
        tag = scene.tag[ids].gather(1, hit.prim.clamp(min=0).unsqueeze(1)).squeeze(1)
        code = torch.where(hit.prim >= 0, crash_code_of_tag(tag),
                           torch.where(hit.prim == GROUND, CRASH_GROUND, CRASH_NONE))
        out[ids] = code
        substep[ids] = hit.first_substep
    return out, substep
