"""The one rollout loop: a policy flies a :class:`RacingEnv` until every env has ended its episodes.

``dronerace fly`` (:mod:`dronerace.app.fly`) and the evaluation (:mod:`dronerace.evaluate.rollout`)
both iterate :func:`rollout` and record what they need from each :class:`Transition`; neither
reads the env's internals. The policy interface is the evaluation's contract
(:mod:`dronerace.evaluate.policies`): ``policy(obs) -> actions``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import torch
from tensordict import TensorDict
from torch import Tensor

from dronerace.env.racing_env import RacingEnv
from dronerace.env.step_info import StepInfo

Policy = Callable[[TensorDict], Tensor]
"""obs (TensorDict [N], the env's observation groups) -> (N, 4) AETR actions in [-1, 1]."""


@dataclass
class Transition:
    """One env step of a rollout."""

    obs: TensorDict
    """The observation the policy acted on (batch [N])."""
    actions: Tensor
    """(N, 4) AETR in [-1, 1]: the policy's output, clipped."""
    info: StepInfo
    """What the step produced (before the reset of the envs that ended in it)."""


def rollout(env: RacingEnv, policy: Policy, episodes_per_env: int, max_steps: int, check_every: int = 1,
            on_progress: Callable[[int], None] = lambda n: None) -> Iterator[Transition]:
    """Step ``env`` with ``policy`` and yield every step, until each env has ended ``episodes_per_env``
    episodes (checked every ``check_every`` steps, one host sync each) or after ``max_steps`` steps.

    Ended envs re-spawn inside :meth:`RacingEnv.step` (on their track, or a new world with
    ``world_per_episode``) and keep flying, so an env may fly more than its quota between checks.

    Args:
        on_progress: called at each check with the number of newly completed episodes (quota-capped).
    """
    obs = env.get_observations()
    ended = torch.zeros(env.num_envs, dtype=torch.long, device=env.device)
    reported = 0
    for t in range(max_steps):
        with torch.no_grad():
            actions = policy(obs).clamp(-1.0, 1.0)
            next_obs, _, done, extras = env.step(actions)
        yield Transition(obs, actions, extras["step"])
        obs = next_obs
        ended += done.long()
        if (t + 1) % check_every == 0 or t + 1 == max_steps:
            complete = int(ended.clamp(max=episodes_per_env).sum())
            on_progress(complete - reported)
            reported = complete
            if complete == episodes_per_env * env.num_envs:
                return
