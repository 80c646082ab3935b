"""StepInfo's helpers and EnvState's episode start, on hand-made tensors."""

import torch

from dronerace.env.state import EnvState
from dronerace.env.step_info import StepInfo, hold_after
from dronerace.env.terminations import Termination


def test_hold_after_repeats_the_end_substep():
    x = torch.arange(8.0).view(2, 4, 1).expand(2, 4, 2)  # env 0: 0 1 2 3, env 1: 4 5 6 7
    held = hold_after(x, torch.tensor([1, 3]))
    assert held[..., 0].tolist() == [[0, 1, 1, 1], [4, 5, 6, 7]] and torch.equal(held[..., 1], held[..., 0])
    steps = torch.arange(6.0).view(1, 2, 3, 1)  # (N, T, S, 1): an end substep per env step
    assert hold_after(steps, torch.tensor([[0, 2]])).flatten().tolist() == [0, 0, 0, 3, 4, 5]


def test_step_info_flags_follow_the_termination():
    code = torch.tensor([int(t) for t in Termination])  # RUNNING, FINISH, COLLISION, TIMEOUT, OOB, INVALID
    info = StepInfo(trace=None, termination=code, end_substep=code, contact_prim=code,
                    passed=code)
    assert info.done.tolist() == [False, True, True, True, True, True]
    assert info.crashed.tolist() == [False, False, True, False, True, False]
    assert info.timed_out.tolist() == [False, False, False, True, False, False]


def test_begin_episode_resets_only_those_envs():
    state = EnvState.zeros(3, torch.zeros(3, 3), torch.zeros(3))
    state.target += 2
    state.episode_length_buf += 7
    state.episode_sums["progress"] += 1.5
    state.begin_episode(torch.tensor([1]), torch.tensor([[1.0, 2.0, 3.0]]), torch.tensor([4.0]),
                        torch.tensor([[0.25, 0.5, -0.75, 0.125]]))
    assert state.target.tolist() == [3, 1, 3] and state.episode_length_buf.tolist() == [7, 0, 7]
    assert state.episode_sums["progress"].tolist() == [1.5, 0.0, 1.5]
    assert state.spawn_pos_w[1].tolist() == [1.0, 2.0, 3.0] and state.target_dist.tolist() == [0.0, 4.0, 0.0]
    assert state.last_action[1].tolist() == [0.25, 0.5, -0.75, 0.125] and not state.last_action[0].any()
