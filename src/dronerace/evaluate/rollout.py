"""Fly one case: build its env, run the policy until every env has flown its episodes, record.

The loop is the env's :func:`dronerace.env.rollout.rollout` with ``drop_finished``: an env leaves
the batch right after the step that ends its last episode, so the envs whose episodes end early
are not stepped, recorded or post-processed while the last ones time out. Each step is recorded
from its :class:`~dronerace.env.step_info.StepInfo` alone (the physics trace, the termination,
the contact substep and primitive, the waypoints passed), with the flying envs' scenes for the
clearances. Per env step the record stays on the device: a handful of (K, S) tensors of the K envs
still flying; the host syncs are the env's own, the rollout's check of which envs are done, and
the progress report every :data:`CHECK_EVERY` steps.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import torch
from torch import Tensor

from dronerace.env.config import STRESS_INIT, EnvCfg, Mode
from dronerace.env.memory import check_memory, env_bytes, record_bytes, scene_prims
from dronerace.env.racing_env import RacingEnv
from dronerace.env.randomize import flown_track
from dronerace.env.rollout import rollout
from dronerace.env.step_info import StepInfo, hold_after
from dronerace.evaluate.clearance import body_clearance, step_centre_clearance
from dronerace.evaluate.metrics import CRASH_GROUND, CRASH_NONE, SampleTable, crash_code_of_tag
from dronerace.evaluate.policies import check_policy, resolve_policy
from dronerace.evaluate.recording import EpisodeTable, Recorder, StepRecord, Trajectory, episode_index, split_episodes
from dronerace.evaluate.replays import MAX_DEPTH_WIDTH, Replay, cut_replays
from dronerace.evaluate.suites import Case
from dronerace.world.collision import GROUND
from dronerace.world.levels import load_level
from dronerace.world.scene import Scene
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
    part_labels: list[str] | None = None
    """on a track file: what each scene slot belongs to (``TrackSpec.part_labels``); None on random tracks."""


def case_env_cfg(base: EnvCfg, case: Case) -> EnvCfg:
    """The env config of a case: its level or track, the stress initialization, its time limit."""
    step_dt = base.sim.step_dt
    episode = replace(base.episode, max_steps=max(1, round(case.timeout_s / step_dt)))
    cfg = replace(base, init=STRESS_INIT, randomize_dynamics=False)
    if case.level is not None:
        return replace(cfg, world=load_level(case.level), episode=replace(episode, mode=Mode.SEGMENT))
    return replace(cfg, episode=replace(episode, mode=Mode.TRACK, track=case.track, obstacles=case.obstacles,
                                        only_obstacles=case.only_obstacles, mirror=case.mirror))


def case_memory(case: Case, base: EnvCfg, record: int = 0) -> int:
    """Estimated peak bytes of :func:`fly_case` (:mod:`dronerace.env.memory`): the env batch and the
    record of every step, as if every episode ran to its time limit."""
    cfg = case_env_cfg(base, case)
    depth_px = 0
    if cfg.obs.camera:
        stride = -(-cfg.camera.width // MAX_DEPTH_WIDTH)
        depth_px = -(-cfg.camera.width // stride) * -(-cfg.camera.height // stride)
    steps = case.episodes_per_env * cfg.episode.max_steps
    return (env_bytes(cfg, case.num_envs, scene_prims(cfg))
            + record_bytes(cfg.sim.substeps, case.num_envs, steps, min(record, case.num_envs), depth_px))


def check_case_memory(case: Case, base: EnvCfg, device: str, record: int = 0) -> None:
    """Refuse a case whose :func:`case_memory` exceeds the machine's limit, before allocating it.

    Raises:
        DroneraceError: naming the case, its envs and episodes, the estimate and the limit.
    """
    check_memory(case_memory(case, base, record),
                 f"case {case.name} ({case.num_envs} envs x {case.episodes_per_env} episodes of up to "
                 f"{case.timeout_s:g} s)", device,
                 "give fewer --episodes or --tracks-per-level, or a track with fewer obstacles")


def fly_case(case: Case, policy_spec: str, base: EnvCfg, device: str,
             on_progress: Callable[[int], None] = lambda n: None, record: int = 0) -> CaseRollout:
    """Fly every episode of ``case`` with the policy ``policy_spec``.

    Args:
        on_progress: called with the number of newly completed episodes (for a progress bar).
        record: episodes to keep for the replay viewer (see :mod:`dronerace.evaluate.replays`);
            0 keeps none and adds no work to the loop.
    """
    cfg = case_env_cfg(base, case)
    check_case_memory(case, base, device, record)  # before the allocation, not as its traceback
    env = RacingEnv(cfg, case.num_envs, device, seed=case.seed)
    try:
        world = env.world  # all N tracks for the whole case (re-spawns keep them; env.world shrinks)
        policy = resolve_policy(policy_spec, env, device)
        check_policy(policy, env.get_observations(), case.num_envs)
        plot_envs = list(range(case.num_envs if case.level is None else min(PLOTTED_LEVEL_TRACKS, case.num_envs)))
        plot_idx = torch.tensor(plot_envs, device=env.device, dtype=torch.long)
        recorder = Recorder()
        gates = torch.zeros(case.num_envs, dtype=torch.long, device=env.device)  # per env, this episode
        replayed = min(record, case.num_envs)  # replays lie on envs 0..replayed-1
        envs, flying_replayed = None, 0  # the replayed envs still flying are the first rows
        for step in rollout(env, policy, case.episodes_per_env, case.episodes_per_env * cfg.episode.max_steps,
                            CHECK_EVERY, on_progress, drop_finished=True):
            if step.envs is not envs:  # envs were dropped (or the first step)
                envs = step.envs
                flying_replayed = int((envs < replayed).sum()) if replayed else 0
            passed = gates[envs] + step.info.passed
            with torch.no_grad():
                rec_step = _step_record(env.world.scene, step.info, passed)
                if replayed:
                    rec_step.actions = step.actions[:flying_replayed].clone()
                    rec_step.depth = _depth_u8(step.obs, flying_replayed)
                recorder.record(rec_step, envs)
            gates[envs] = torch.where(step.info.done, 0, passed)
        world = world.to("cpu")
    finally:
        env.close()
    rec = recorder.finish(case.num_envs)
    episode_id, active = episode_index(rec.done, case.episodes_per_env)
    rec.clearance_body = body_clearance(world.scene, hold_after(rec.pos_w, rec.end_substep),
                                        hold_after(rec.quat_w, rec.end_substep), rec.clearance, episode_id, active,
                                        cfg.drone_box)
    table, samples, trajs = split_episodes(rec, case.episodes_per_env, plot_idx.cpu())
    step_dt = cfg.sim.step_dt
    replays = cut_replays(rec, table, case.episodes_per_env, world, step_dt, record) if replayed else []
    world = world.select(plot_idx.cpu())
    labels = flown_track(cfg).part_labels() if case.track is not None else None
    return CaseRollout(case, table, samples, trajs, world, plot_envs, step_dt, replays, labels)


def _depth_u8(obs, count: int) -> Tensor | None:
    """(count, H', W') uint8 depth frames of the first ``count`` rows, ``round(255 * depth)``,
    subsampled to at most :data:`MAX_DEPTH_WIDTH` px wide; None if there is no camera."""
    if "depth" not in obs.keys():
        return None
    depth = obs["depth"][:count, 0]
    stride = -(-depth.shape[-1] // MAX_DEPTH_WIDTH)
    return (depth[:, ::stride, ::stride] * 255.0).round().clamp(0, 255).to(torch.uint8)


def _step_record(scene: Scene, info: StepInfo, gates: Tensor) -> StepRecord:
    """The record of one step. scene: the K envs flying; gates: (K,) long, passed so far this episode."""
    trace, prim = info.trace, info.contact_prim
    tag = scene.tag.gather(1, prim.clamp(min=0).unsqueeze(1)).squeeze(1) if scene.num_prims else prim
    crash_with = torch.where(prim >= 0, crash_code_of_tag(tag), torch.where(prim == GROUND, CRASH_GROUND, CRASH_NONE))
    return StepRecord(
        speed=trace.vel_w.norm(dim=-1), ang_speed=trace.ang_vel_b.norm(dim=-1),
        motor_cmd=trace.motor_cmd.mean(dim=-1),
        clearance=step_centre_clearance(scene, hold_after(trace.pos_w, info.end_substep)),
        pos_w=trace.pos_w, quat_w=trace.quat_w, done=info.done, termination=info.termination,
        crash_with=crash_with, crash_prim=prim.clamp(min=-1), crash_substep=info.contact_substep,
        end_substep=info.end_substep,
        gates_passed=gates.clone())
