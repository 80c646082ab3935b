"""Shared factories of the env tests (tests/env is on sys.path under pytest's default import mode)."""

import torch

from dronerace.env.rewards import RewardInputs


def make_inputs(n: int = 2, **overrides) -> RewardInputs:
    """Neutral inputs (every term ~0 except perception) for n envs; overrides replace fields."""
    base = dict(
        target_dist=torch.zeros(n), prev_target_dist=torch.zeros(n), passed=torch.zeros(n, dtype=torch.long),
        cam_pos_w=torch.zeros(n, 3), cam_axis_w=torch.tensor([[1.0, 0, 0]]).repeat(n, 1),
        target_pos_w=torch.tensor([[10.0, 0, 0]]).repeat(n, 1), target_pos_g=torch.tensor([[-5.0, 0, 0]]).repeat(n, 1),
        target_width=torch.full((n,), 1.5), target_height=torch.full((n,), 1.5),
        action=torch.zeros(n, 4), prev_action=torch.zeros(n, 4), vel_b=torch.zeros(n, 3),
        crashed=torch.zeros(n, dtype=torch.bool), timed_out=torch.zeros(n, dtype=torch.bool),
    )
    base.update(overrides)
    return RewardInputs(**base)
