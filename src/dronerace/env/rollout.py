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
    """The observation the policy acted on (batch [K], the envs still flying)."""
    actions: Tensor
    """(K, 4) AETR in [-1, 1]: the policy's output, clipped."""
    info: StepInfo
    """What the step produced (before the reset of the envs that ended in it)."""
    envs: Tensor
    """(K,) long, ascending: the env (0..N-1 of the env as it was built) of each row. The same
    tensor object from step to step until envs are dropped (``drop_finished``); all N without."""


def rollout(env: RacingEnv, policy: Policy, episodes_per_env: int, max_steps: int, check_every: int = 1,
            on_progress: Callable[[int], None] = lambda n: None, drop_finished: bool = False
            ) -> Iterator[Transition]:
    """Step ``env`` with ``policy`` and yield every step, until each env has ended ``episodes_per_env``
    episodes (checked every ``check_every`` steps, one host sync each) or after ``max_steps`` steps.

    Ended envs re-spawn inside :meth:`RacingEnv.step` (on their track, or a new world with
    ``world_per_episode``) and keep flying, so an env may fly more than its quota between checks.
    With ``drop_finished``, an env is dropped from ``env`` (:meth:`RacingEnv.keep`) right after the
    step that ends its last episode, so no env flies past its quota and the batch shrinks as envs
    finish (one host sync per step); ``env`` is left holding the envs that were still flying.
    Dropped envs draw no more spawns from the shared generator, so the later spawns of the others
    differ from those of a run without dropping (the first episode of every env is the same).

    Args:
        on_progress: called at each check with the number of newly completed episodes (quota-capped).
    """
    obs = env.get_observations()
    envs = torch.arange(env.num_envs, device=env.device)
    ended = torch.zeros(env.num_envs, dtype=torch.long, device=env.device)
    dropped = 0  # envs dropped, each with its quota flown
    reported = 0
    for t in range(max_steps):
        with torch.no_grad():
            actions = policy(obs).clamp(-1.0, 1.0)
            next_obs, _, done, extras = env.step(actions)
        yield Transition(obs, actions, extras["step"], envs)
        obs = next_obs
        ended += done.long()
        all_done = False
        if drop_finished:
            left = ended < episodes_per_env
            flying = int(left.sum())  # the host sync of dropping
            all_done = flying == 0
            if 0 < flying < env.num_envs:
                keep = left.nonzero().squeeze(-1)
                dropped += env.num_envs - flying
                env.keep(keep)
                envs, ended, obs = envs[keep], ended[keep], env.get_observations()
        if all_done or (t + 1) % check_every == 0 or t + 1 == max_steps:
            complete = dropped * episodes_per_env + int(ended.clamp(max=episodes_per_env).sum())
            on_progress(complete - reported)
            reported = complete
            if complete == episodes_per_env * (dropped + env.num_envs):
                return
