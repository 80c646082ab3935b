"""Splitting per-env step streams into episodes."""

import pytest
import torch

from dronerace.env.terminations import Termination
from dronerace.evaluate.metrics import CRASH_GROUND, CRASH_NONE
from dronerace.evaluate.recording import Recorder, StepRecord, episode_index, split_episodes

N, T, S = 2, 5, 2
# env 0 ends episodes at t = 1, 3 (and a third at t = 4, beyond the quota); env 1 at t = 2, 4
DONE = torch.tensor([[0, 1, 0, 1, 1], [0, 0, 1, 0, 1]], dtype=torch.bool)
TERM = torch.tensor([[0, 1, 0, 0, 2], [0, 0, 2, 0, 1]])


def _finish(rec: Recorder):
    out = rec.finish(N)
    out.clearance_body = out.clearance - 1
    return out


def _record() -> Recorder:
    rec = Recorder()
    envs = torch.arange(N)
    for t in range(T):
        speed = torch.full((N, S), float(t)) + torch.tensor([[0.0], [10.0]])
        rec.record(StepRecord(
            speed=speed, ang_speed=speed * 0, motor_cmd=speed * 0 + 0.5, clearance=speed[:, 0] - 5,
            pos_w=torch.full((N, S, 3), float(t)), quat_w=torch.zeros(N, S, 4),
            done=DONE[:, t], termination=TERM[:, t],
            crash_with=torch.full((N,), CRASH_GROUND), crash_prim=torch.full((N,), -1),
            crash_substep=torch.full((N,), -1), end_substep=torch.full((N,), S - 1),
            gates_passed=torch.tensor([t, 2 * t])), envs)
    return rec


def test_split_counts_steps_and_ignores_episodes_past_quota() -> None:
    table, samples, trajs = split_episodes(_finish(_record()), 2, plot_envs=torch.tensor([1]))
    assert table.env.tolist() == [0, 0, 1, 1]
    assert table.index.tolist() == [0, 1, 0, 1]
    assert table.steps.tolist() == [2, 2, 3, 2]
    assert table.termination.tolist() == [Termination.COLLISION, Termination.FINISH,
                                          Termination.TIMEOUT, Termination.COLLISION]
    assert table.crash_with.tolist() == [CRASH_GROUND, CRASH_NONE, CRASH_NONE, CRASH_GROUND]
    assert table.gates_passed.tolist() == [1, 3, 4, 8]
    # env 0 flies 4 active steps, env 1 all 5: 9 steps x 2 substeps
    assert samples.episode.tolist() == [0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 3, 3, 3, 3]
    assert samples.speed[:8].tolist() == [0, 0, 1, 1, 2, 2, 3, 3]
    assert samples.last_step.nonzero().flatten().tolist() == [2, 3, 6, 7, 12, 13, 16, 17]
    assert [(tr.env, tr.index, tr.pos_w.shape[0]) for tr in trajs] == [(1, 0, 6), (1, 1, 4)]
    assert trajs[1].speed.tolist() == [13, 13, 14, 14]
    # per-step clearances repeat over the step's substeps
    assert samples.clearance[:4].tolist() == [-5, -5, -4, -4]
    assert samples.clearance_body[-2:].tolist() == [8, 8]
    assert trajs[1].pos_w[:, 0].tolist() == [3, 3, 4, 4]


def test_split_refuses_unfinished_env() -> None:
    with pytest.raises(RuntimeError, match="env 1 ended 2 episodes, fewer than 3"):
        split_episodes(_finish(_record()), 3, plot_envs=torch.tensor([], dtype=torch.long))


def test_episode_index() -> None:
    ids, active = episode_index(DONE, 2)
    assert ids.tolist() == [[0, 0, 1, 1, 2], [2, 2, 2, 3, 3]]
    assert active.tolist() == [[True] * 4 + [False], [True] * 5]


def test_split_needs_body_clearance() -> None:
    with pytest.raises(ValueError, match="clearance_body"):
        split_episodes(_record().finish(N), 2, plot_envs=torch.tensor([0]))


def test_finish_without_steps() -> None:
    with pytest.raises(ValueError, match="no step"):
        Recorder().finish(N)


def test_finish_pads_dropped_envs_and_split_ignores_the_padding() -> None:
    # the stream of _record with env 0 dropped after its second episode (t = 3): t = 4 holds env 1
    # alone, its row 0; env 0's t = 4 is zeros, done False; replayed actions cover env 0 only
    full, rec, envs = _record(), Recorder(), torch.arange(N)
    for t, step in enumerate(full._steps):
        step.actions = torch.full((1, 4), float(t))
        if t == 4:
            envs = torch.tensor([1])
            step = StepRecord(**{k: None if v is None else v[1:] for k, v in vars(step).items()})
            step.actions = torch.zeros(0, 4)
        rec.record(step, envs)
    out = _finish(rec)
    assert out.speed.shape == (N, T, S) and out.actions.shape == (1, T, 4)
    assert out.speed[0, 4].tolist() == [0, 0] and not bool(out.done[0, 4]) and out.speed[1, 4].tolist() == [14, 14]
    assert out.actions[0, :, 0].tolist() == [0, 1, 2, 3, 0]
    want = _finish(_record())
    plot = torch.tensor([0, 1])
    for a, b in zip(split_episodes(out, 2, plot)[:2], split_episodes(want, 2, plot)[:2]):
        assert all(torch.equal(getattr(a, f), getattr(b, f)) for f in vars(a))
