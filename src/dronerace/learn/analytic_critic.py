"""A learned value for the tail of each analytic window (``analytic.critic``; SHAC, Xu et al. 2022).

A window of ``H`` policy steps sees only the loss inside it: a change that gains progress in the
window and crashes after it is a gain. With the critic the window's loss per env is

    sum_t d_t c_t + d_H V(s_H),   d_0 = 1, d_{t+1} = gamma d_t (back to 1 after an episode's end),

with ``c_t`` the step's loss (the weighted terms of :mod:`dronerace.learn.analytic_loss`, plus
``crash_cost`` on a step that ends in a crash) and ``V(s_H)`` the critic's value of the state the
window ends in, dropped where the last step ended the episode (:func:`window_cost`). Everything is
a cost, in the loss's units (lower is better): ``V`` predicts the discounted loss-to-go, negative
while the drone flies toward its gates. The critic's weights are held fixed in that term, so its
gradient reaches the policy through ``V``'s input (the differentiable state) only.

After the policy's step the critic is fitted on the window's detached step costs: TD(lambda)
targets from its own values before the fit (:func:`td_lambda_targets`), a few epochs of Adam on
minibatches of the window's states (:meth:`WindowCritic.fit`). No value is bootstrapped past an
episode's end, whatever ended it (a time-out too, as PPO's ``bootstrap_time_outs`` false): the
cost stream stops there, and a crash adds ``crash_cost``.
"""

from __future__ import annotations

import dataclasses

import torch
from rsl_rl.utils import reduce_gradients_in_buckets
from tensordict import TensorDict
from torch import Tensor

from dronerace.learn.config import AnalyticCfg, PolicyCfg
from dronerace.learn.models import TrunkModel
from dronerace.learn.signals import device_scope

STATE_KEYS = ("analytic_critic_state_dict", "analytic_critic_optimizer_state_dict")
"""A checkpoint's keys of the critic's weights and of its Adam state (present only with ``analytic.critic``)."""


def window_cost(costs: Tensor, ends: Tensor, tail: Tensor, gamma: float) -> Tensor:
    """(N,) the discounted cost of a window, closed by the value of its last state.

    Args:
        costs: (H, N) loss units, each step's loss (differentiable).
        ends: (H, N) bool, the episode ended in that step (no bootstrap past it; the discount
            restarts at 1 for the next episode).
        tail: (N,) loss units, V of the state after the window's last step.
        gamma: discount per policy step.

    Returns:
        ``sum_t d_t c_t + d_H V`` (the tail only where the last step did not end the episode).
    """
    total = torch.zeros_like(tail)
    discount = torch.ones_like(tail)
    for cost, end in zip(costs, ends):
        total = total + discount * cost
        discount = torch.where(end, torch.ones_like(discount), gamma * discount)
    return total + torch.where(ends[-1], torch.zeros_like(tail), discount * tail)


def td_lambda_targets(costs: Tensor, next_values: Tensor, ends: Tensor, gamma: float, lam: float) -> Tensor:
    """(H, N) TD(lambda) targets of the discounted cost-to-go of the window's states s_0 .. s_{H-1}.

    ``G_t = c_t + gamma (1 - end_t) ((1 - lam) V(s_{t+1}) + lam G_{t+1})``, with ``G_H = V(s_H)``.

    Args:
        costs: (H, N) loss units, each step's loss (detached).
        next_values: (H, N) loss units, V(s_{t+1}) of the state after each step (ignored where it ended
            the episode: that state is the next episode's start).
        ends: (H, N) bool, the episode ended in that step.
        gamma: discount per policy step.
        lam: TD(lambda).
    """
    targets = torch.empty_like(costs)
    ahead = next_values[-1]
    for t in reversed(range(costs.shape[0])):
        onward = gamma * ((1.0 - lam) * next_values[t] + lam * ahead)
        ahead = costs[t] + torch.where(ends[t], torch.zeros_like(onward), onward)
        targets[t] = ahead
    return targets


class WindowCritic:
    """V(s) on the actor's observation groups (float32 :class:`~dronerace.learn.models.TrunkModel`), its Adam."""

    def __init__(self, obs: TensorDict, groups: list[str], cfg: AnalyticCfg, policy: PolicyCfg,
                 generator: torch.Generator, world_size: int = 1, bucket_mb: float = 0.0) -> None:
        """Args:
            obs: one observation TensorDict (shapes only).
            groups: the groups V reads, in concatenation order (the actor's).
            cfg: the analytic settings (critic_*, gamma, lam).
            policy: the policy's settings; the critic takes its activation, with ``critic_hidden_dims``.
            generator: draws the initial weights and the minibatch permutations (the policy's: saved
                with every checkpoint).
            world_size: torchrun processes whose critic gradients are averaged (1: none).
            bucket_mb: MB per gradient all-reduce bucket.
        """
        self.cfg, self.generator = cfg, generator
        self.world_size, self.bucket_mb = world_size, bucket_mb
        shape = dataclasses.replace(policy, hidden_dims=cfg.critic_hidden_dims)
        with device_scope(generator.device):  # train=False: float32 whatever policy.train_precision says
            self.net = TrunkModel(obs, {"critic": groups}, "critic", 1, shape, generator, stochastic=False,
                                  value_head=False)
        self.params = list(self.net.parameters())
        self.optimizer = torch.optim.Adam(self.params, lr=cfg.critic_learning_rate)

    def tail_value(self, obs: TensorDict) -> Tensor:
        """(N,) V(obs) with the weights held fixed: its gradient reaches ``obs`` only."""
        weights = {name: p.detach() for name, p in self.net.named_parameters()}
        return torch.func.functional_call(self.net, weights, (obs,)).squeeze(-1)

    def fit(self, observations: TensorDict, costs: Tensor, ends: Tensor) -> Tensor:
        """Fit V on one window; returns (2,): the mean squared error of the fit's minibatches and the
        mean value of the window's states before it (loss units).

        Args:
            observations: [H + 1, N] the states s_0 .. s_H the window flew through (detached).
            costs: (H, N) loss units, the steps' losses (detached).
            ends: (H, N) bool, the episode ended in that step.
        """
        horizon, n = costs.shape
        with torch.no_grad():
            values = self.net(observations.flatten(0, 1)).view(horizon + 1, n)
            targets = td_lambda_targets(costs, values[1:], ends, self.cfg.gamma, self.cfg.lam).flatten()
        states = observations[:-1].flatten(0, 1)
        error = torch.zeros((), device=costs.device)
        for _ in range(self.cfg.critic_epochs):
            perm = torch.randperm(horizon * n, generator=self.generator, device=self.generator.device)
            for mb in perm.to(costs.device).tensor_split(self.cfg.critic_minibatches):
                loss = (self.net(states[mb]).squeeze(-1) - targets[mb]).square().mean()
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                if self.world_size > 1:
                    reduce_gradients_in_buckets(self.params, self.world_size, self.bucket_mb)
                self.optimizer.step()
                error += loss.detach()
        return torch.stack((error / (self.cfg.critic_epochs * self.cfg.critic_minibatches), values[:-1].mean()))

    def broadcast(self) -> None:
        """Rank 0's initial weights on every torchrun process (each drew its own from its generator)."""
        for tensor in self.net.state_dict().values():
            torch.distributed.broadcast(tensor, src=0)

    def state_dict(self) -> dict:
        """The weights and Adam's state, under the checkpoint's keys :data:`STATE_KEYS`."""
        return {STATE_KEYS[0]: self.net.state_dict(), STATE_KEYS[1]: self.optimizer.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        """Inverse of :meth:`state_dict` (``state``: a checkpoint holding its keys)."""
        self.net.load_state_dict(state[STATE_KEYS[0]], strict=True)
        self.optimizer.load_state_dict(state[STATE_KEYS[1]])
