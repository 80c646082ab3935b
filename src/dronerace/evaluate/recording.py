"""Episode recorder: what one rollout keeps per env step, and how it splits into episodes.

The rollout appends one :class:`StepRecord` per env step (device tensors, no host sync), of the
envs still flying: the evaluation drops an env from the batch once it has flown its quota
(:func:`dronerace.env.rollout.rollout` with ``drop_finished``). At the end, :meth:`Recorder.finish`
moves everything to the CPU once, into (N, T) streams whose steps after an env was dropped are
zeros, and :func:`split_episodes` cuts the per-env streams into episodes: each env runs
``episodes_per_env`` episodes back to back on its own track (the env re-spawns a finished drone
itself), and anything an env flies (or holds as zeros) after its quota is ignored.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import torch
from torch import Tensor

from dronerace.env.terminations import Termination
from dronerace.evaluate.metrics import CRASH_NONE, SampleTable


@dataclass
class StepRecord:
    """One env step of the K envs still flying, with S physics substeps (rows in the order of the
    step's ``envs``, see :meth:`Recorder.record`)."""

    speed: Tensor
    """(N, S) m/s: world-frame linear speed at each substep."""
    ang_speed: Tensor
    """(N, S) rad/s: norm of the body rates at each substep."""
    motor_cmd: Tensor
    """(N, S) in [0, 1]: average of the four motor commands at each substep."""
    clearance: Tensor
    """(N,) m: minimum over the step's substeps up to ``end_substep`` of the body centre's signed
    distance to the scene."""
    pos_w: Tensor
    """(N, S, 3) m, world frame: body origin after each substep."""
    quat_w: Tensor
    """(N, S, 4) (w, x, y, z), body -> world, after each substep."""
    done: Tensor
    """(N,) bool: the episode ended in this step (the env has already re-spawned the drone)."""
    termination: Tensor
    """(N,) long, a :class:`Termination` (``RUNNING`` where not ``done``)."""
    crash_with: Tensor
    """(N,) long, a crash code (see :data:`CRASH_WITH_NAMES`); read only where ``done``."""
    crash_prim: Tensor
    """(N,) long: scene slot of the primitive hit, -1 for none or the ground; read only where ``done``."""
    crash_substep: Tensor
    """(N,) long: substep 0..S-1 of the first contact, -1 where there was none."""
    end_substep: Tensor
    """(N,) long: the last substep of the step that counts (the crash substep on a crash step, else
    S-1; ``StepInfo.end_substep``): the safety margins ignore the substeps after it."""
    gates_passed: Tensor
    """(N,) long: waypoints passed in the episode so far, counted before any re-spawn."""
    actions: Tensor | None = None
    """(R, 4) AETR in [-1, 1] of the R replayed envs still flying, the first R rows (the clipped
    policy output), or None when no replay is recorded (then nothing is kept)."""
    depth: Tensor | None = None
    """(R, H, W) uint8 of the R replayed envs still flying: the depth frame the policy saw before
    choosing this step's action, ``round(255 * normalized depth)``; None without replay or camera."""


@dataclass
class Recording:
    """A whole rollout on the CPU: the fields of :class:`StepRecord` stacked along T env steps,
    each (N, T, ...) (zeros, ``done`` False, at the steps after an env was dropped), plus the
    body-box clearance filled in after the rollout."""

    speed: Tensor
    ang_speed: Tensor
    motor_cmd: Tensor
    clearance: Tensor
    pos_w: Tensor
    quat_w: Tensor
    done: Tensor
    termination: Tensor
    crash_with: Tensor
    crash_prim: Tensor
    crash_substep: Tensor
    end_substep: Tensor
    gates_passed: Tensor
    actions: Tensor | None = None
    """(K, T, 4) AETR of the replayed envs, or None."""
    depth: Tensor | None = None
    """(K, T, H, W) uint8 depth frames of the replayed envs, or None."""
    clearance_body: Tensor | None = None
    """(N, T) m: minimum collision-box clearance of each step where it can be its episode's
    minimum, +inf elsewhere (see :func:`dronerace.evaluate.clearance.body_clearance`)."""


@dataclass
class EpisodeTable:
    """Per-episode outcomes of one rollout, E = N * episodes_per_env rows (env-major)."""

    env: Tensor
    """(E,) long: env (= track) index."""
    index: Tensor
    """(E,) long: episode number within its env."""
    termination: Tensor
    """(E,) long, a :class:`Termination`."""
    crash_with: Tensor
    """(E,) long, a crash code; ``CRASH_NONE`` unless crashed."""
    crash_prim: Tensor
    """(E,) long: scene slot of the primitive hit (its env's scene), -1 unless crashed into one."""
    gates_passed: Tensor
    """(E,) long: waypoints passed."""
    steps: Tensor
    """(E,) long: env steps the episode lasted."""


@dataclass
class Trajectory:
    """The path of one plotted episode."""

    env: int
    index: int
    pos_w: Tensor
    """(K, 3) m, world frame: one row per physics substep."""
    speed: Tensor
    """(K,) m/s."""
    termination: int


class Recorder:
    """Collects :class:`StepRecord` s on the rollout's device."""

    def __init__(self) -> None:
        self._steps: list[StepRecord] = []
        self._envs: list[Tensor] = []

    def record(self, step: StepRecord, envs: Tensor) -> None:
        """Append one step. envs: (K,) long, ascending: the env of each of the step's rows (the
        rollout's ``Transition.envs``, the same tensor object until envs are dropped); a field of
        R < K rows (the replayed envs) holds the envs ``envs[:R]``."""
        self._steps.append(step)
        self._envs.append(envs)

    def __len__(self) -> int:
        return len(self._steps)

    def finish(self, num_envs: int) -> Recording:
        """Stack the steps along T into (N, T, ...) streams on the CPU (one transfer per field and
        run of steps with the same envs); a field that is None in the first step (no replay, no
        camera) stays None. num_envs: N, the envs the rollout began with."""
        if not self._steps:
            raise ValueError("Recorder.finish: no step was recorded")
        runs, start = [], 0  # (first step, end step, envs) of each run of steps with the same envs
        for t in range(1, len(self._steps) + 1):
            if t == len(self._steps) or self._envs[t] is not self._envs[start]:
                runs.append((start, t, self._envs[start].cpu()))
                start = t
        out = {}
        for f in fields(StepRecord):
            first = getattr(self._steps[0], f.name)
            if first is None:
                out[f.name] = None
                continue
            rows = num_envs if first.shape[0] == self._envs[0].shape[0] else first.shape[0]
            full = torch.zeros((rows, len(self._steps), *first.shape[1:]), dtype=first.dtype)
            for lo, hi, envs in runs:
                part = torch.stack([getattr(s, f.name) for s in self._steps[lo:hi]], 1).cpu()
                full[envs[:part.shape[0]], lo:hi] = part
            out[f.name] = full
        return Recording(**out)


def episode_index(done: Tensor, episodes_per_env: int) -> tuple[Tensor, Tensor]:
    """Which kept episode each env step belongs to.

    Args:
        done: (N, T) bool: an episode ended at this step.
        episodes_per_env: episodes kept per env.

    Returns:
        episode_id: (N, T) long, ``env * episodes_per_env + k`` for the env's k-th episode.
        active: (N, T) bool: the step belongs to a kept episode.
    """
    d = done.long()
    before = d.cumsum(1) - d  # episodes ended before this step
    env = torch.arange(done.shape[0], device=done.device).unsqueeze(1)
    return env * episodes_per_env + before, before < episodes_per_env


def split_episodes(rec: Recording, episodes_per_env: int, plot_envs: Tensor
                   ) -> tuple[EpisodeTable, SampleTable, list[Trajectory]]:
    """Cut the per-env streams of a rollout into episodes.

    Args:
        rec: the rollout, with ``clearance_body`` filled in; every env must have ended
            ``episodes_per_env`` episodes.
        episodes_per_env: episodes kept per env (later ones are ignored).
        plot_envs: (K,) long: the envs whose trajectories are returned.

    Returns:
        The episode table, the substep samples (episode ids index the table's rows) and the
        trajectories of every kept episode of the plotted envs.
    """
    if rec.clearance_body is None:
        raise ValueError("split_episodes: fill rec.clearance_body first (clearance.body_clearance)")
    n, t = rec.done.shape
    s = rec.speed.shape[2]
    ended = rec.done.long().sum(1)
    if bool((ended < episodes_per_env).any()):
        short = int((ended < episodes_per_env).nonzero()[0])
        raise RuntimeError(f"split_episodes: env {short} ended {int(ended[short])} episodes, "
                           f"fewer than {episodes_per_env}")
    episode_id, active = episode_index(rec.done, episodes_per_env)
    before = episode_id - torch.arange(n).unsqueeze(1) * episodes_per_env
    final = rec.done & active  # (N, T): last step of a kept episode

    env_idx, step_idx = final.nonzero(as_tuple=True)  # row-major: env-major, then time
    order = episode_id[env_idx, step_idx]
    assert torch.equal(order, torch.arange(n * episodes_per_env)), "episodes out of order"
    termination = rec.termination[env_idx, step_idx]
    crashed = termination == Termination.COLLISION
    steps = torch.zeros(n * episodes_per_env, dtype=torch.long).scatter_add(
        0, episode_id[active], torch.ones(int(active.sum()), dtype=torch.long))
    table = EpisodeTable(
        env=env_idx, index=before[env_idx, step_idx], termination=termination,
        crash_with=torch.where(crashed, rec.crash_with[env_idx, step_idx], CRASH_NONE),
        crash_prim=torch.where(crashed, rec.crash_prim[env_idx, step_idx], -1),
        gates_passed=rec.gates_passed[env_idx, step_idx], steps=steps)

    # per-step values repeat over their substeps (the step minimum is the minimum of its substeps)
    def per_sample(x: Tensor) -> Tensor:  # (N, T) -> (M_steps, S) over the substeps of active steps
        return x.unsqueeze(-1).expand(n, t, s)[active]

    samples = SampleTable(
        episode=per_sample(episode_id), last_step=per_sample(final),
        speed=rec.speed[active], ang_speed=rec.ang_speed[active], motor_cmd=rec.motor_cmd[active],
        clearance=per_sample(rec.clearance), clearance_body=per_sample(rec.clearance_body))
    samples = SampleTable(**{f.name: getattr(samples, f.name).reshape(-1) for f in fields(SampleTable)})
    return table, samples, _trajectories(rec, episode_id, active, plot_envs, table)


def _trajectories(rec: Recording, episode_id: Tensor, active: Tensor, plot_envs: Tensor,
                  table: EpisodeTable) -> list[Trajectory]:
    out = []
    for env in plot_envs.tolist():
        ids = episode_id[env]
        for ep in torch.unique(ids[active[env]]).tolist():
            sel = active[env] & (ids == ep)
            out.append(Trajectory(env=env, index=int(table.index[ep]),
                                  pos_w=rec.pos_w[env][sel].reshape(-1, 3),
                                  speed=rec.speed[env][sel].reshape(-1),
                                  termination=int(table.termination[ep])))
    return out
