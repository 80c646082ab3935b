"""PPO on rsl-rl-lib 5.5.1 with the rl_games features the original recipe uses.

:class:`RacingPPO` subclasses ``rsl_rl.algorithms.PPO`` and keeps its storage, acting and
distributed plumbing. It adds what rsl_rl lacks (reference §13):

* reward scale (rl_games ``reward_shaper``) applied to the learning signal only;
* value normalization (rl_games ``normalize_value``): the critic predicts returns normalized by a
  running mean/std of the returns; values are de-normalized for GAE;
* the bounds loss on the action mean (rl_games ``bounds_loss_coef``, soft bound 1.1);
* rl_games' value loss scale (``0.5 * critic_coef``), one global gradient-norm clip, and
  adaptive-lr bounds [lr_min, lr_max];
* minibatch permutations and action noise drawn from an explicit ``torch.Generator`` (rsl_rl
  uses the global RNG), so a resumed run continues bit-for-bit;
* optional time-out bootstrapping (off by default, as in the original).
"""

from __future__ import annotations

from collections.abc import Iterator

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.env import VecEnv
from rsl_rl.modules import EmpiricalNormalization
from rsl_rl.storage import RolloutStorage
from rsl_rl.utils import reduce_gradients_in_buckets
from tensordict import TensorDict
from torch import Tensor, nn

from dronerace.errors import DroneraceError
from dronerace.learn.config import PolicyCfg, PPOCfg, Schedule
from dronerace.learn.models import SharedValueModel, build_actor_critic
from dronerace.learn.signals import device_scope

_VALUE_EPS = 1e-5
"""Added to the running std of the returns (rl_games RunningMeanStd uses 1e-5)."""


def bounds_loss(mu: Tensor, soft_bound: float) -> Tensor:
    """rl_games' bounds loss: mean over the batch of sum_a relu(|mu_a| - soft_bound)^2. mu: (B, A)."""
    return ((mu - soft_bound).clamp_min(0.0).square() + (mu + soft_bound).clamp_max(0.0).square()).sum(-1).mean()


class RacingPPO(PPO):
    """rsl_rl PPO with rl_games' reward scale, value normalization, bounds loss and seeded sampling."""

    def __init__(self, actor: nn.Module, critic: nn.Module, storage: RolloutStorage, cfg: PPOCfg,
                 generator: torch.Generator, device: str = "cpu", multi_gpu_cfg: dict | None = None) -> None:
        num_samples = storage.num_envs * storage.num_transitions_per_env
        super().__init__(
            actor, critic, storage, num_learning_epochs=cfg.num_learning_epochs,
            num_mini_batches=num_samples // cfg.minibatch_size, clip_param=cfg.clip_param, gamma=cfg.gamma,
            lam=cfg.lam, value_loss_coef=cfg.value_loss_coef, entropy_coef=cfg.entropy_coef,
            learning_rate=cfg.learning_rate, max_grad_norm=cfg.max_grad_norm,
            use_clipped_value_loss=cfg.clip_value_loss, schedule=cfg.schedule.value, desired_kl=cfg.desired_kl,
            device=device, multi_gpu_cfg=multi_gpu_cfg)
        self.cfg = cfg
        self.generator = generator
        self.params = list(dict.fromkeys(p for p in (*actor.parameters(), *critic.parameters()) if p.requires_grad))
        self.value_normalizer = EmpiricalNormalization(1, eps=_VALUE_EPS).to(device)

    @staticmethod
    def construct_algorithm(obs: TensorDict, env: VecEnv, cfg: dict, device: str) -> RacingPPO:
        """Build models, storage and the algorithm from the runner's cfg (``policy``, ``ppo``, ``generator``)."""
        for set_name, groups in cfg["obs_groups"].items():
            missing = [g for g in groups if g not in obs]
            if missing:
                raise DroneraceError(f"observation set {set_name!r} needs groups {missing}, but the env "
                                     f"provides {sorted(obs.keys())}")
        policy_cfg: PolicyCfg = cfg["policy"]
        generator: torch.Generator = cfg["generator"]
        with device_scope(device):  # parameters are born on the generator's device
            actor, critic = build_actor_critic(obs, cfg["obs_groups"], env.num_actions, policy_cfg, generator)
        storage = RolloutStorage("rl", env.num_envs, cfg["num_steps_per_env"], obs, [env.num_actions], device)
        return RacingPPO(actor.to(device), critic.to(device), storage, cfg["ppo"], generator, device,
                         cfg["multi_gpu"])

    # ---- rollout ---------------------------------------------------------------------------

    def act(self, obs: TensorDict) -> Tensor:
        """Sample actions (N, A); records the de-normalized values for GAE.

        A shared trunk runs once for the action and the value (rsl_rl's ``act`` runs it per head);
        the transition is the same, bit for bit.
        """
        if not isinstance(self.critic, SharedValueModel):
            actions = super().act(obs)
        else:
            t = self.transition
            t.hidden_states = (None, None)
            values = self.actor.update_distribution_and_value(obs)
            t.actions = actions = self.actor.distribution.sample().detach()
            t.values = values.detach()
            t.actions_log_prob = self.actor.get_output_log_prob(actions).detach()
            t.distribution_params = tuple(p.detach() for p in self.actor.output_distribution_params)
            t.observations = obs
        self.transition.values = self._denormalize(self.transition.values)
        return actions

    def process_env_step(self, obs: TensorDict, rewards: Tensor, dones: Tensor, extras: dict) -> None:
        """Scale the reward; drop ``time_outs`` unless bootstrapping is enabled."""
        if not self.cfg.bootstrap_time_outs:
            extras = {k: v for k, v in extras.items() if k != "time_outs"}
        super().process_env_step(obs, rewards * self.cfg.reward_scale, dones, extras)

    def compute_returns(self, obs: TensorDict) -> None:
        """GAE returns and (optionally normalized) advantages over the whole rollout."""
        st = self.storage
        next_values = self._denormalize(self.critic(obs).detach())
        advantage = torch.zeros_like(next_values)
        for t in reversed(range(st.num_transitions_per_env)):
            not_done = 1.0 - st.dones[t].float()
            # delta_t = r_t + gamma * (1 - done_t) * V(s_t+1) - V(s_t)
            delta = st.rewards[t] + not_done * self.gamma * next_values - st.values[t]
            # A_t = delta_t + gamma * lambda * (1 - done_t) * A_t+1
            advantage = delta + not_done * self.gamma * self.lam * advantage
            st.returns[t] = advantage + st.values[t]
            next_values = st.values[t]
        st.advantages = st.returns - st.values
        if self.cfg.normalize_advantage:
            st.advantages = (st.advantages - st.advantages.mean()) / (st.advantages.std() + 1e-8)

    # ---- update ----------------------------------------------------------------------------

    def update(self) -> dict[str, float]:
        """Epochs of minibatch PPO steps; returns mean losses, the mean KL and the learning rate."""
        st = self.storage
        if self.cfg.normalize_value:
            self.value_normalizer.train()
            self.value_normalizer.update(st.returns.flatten(0, 1))
        b_obs = st.observations.flatten(0, 1)
        b_actions = st.actions.flatten(0, 1)
        b_values = self._normalize(st.values.flatten(0, 1))
        b_returns = self._normalize(st.returns.flatten(0, 1))
        b_adv = st.advantages.flatten(0, 1).squeeze(-1)
        b_logp = st.actions_log_prob.flatten(0, 1).squeeze(-1)
        b_dist = tuple(p.flatten(0, 1) for p in st.distribution_params)
        sums = torch.zeros(5, device=self.device)  # surrogate, value, bounds, entropy, kl
        num_updates = 0
        for mb in self._minibatch_indices():
            obs, actions, adv, old_logp, old_values, returns = (b_obs[mb], b_actions[mb], b_adv[mb], b_logp[mb],
                                                                b_values[mb], b_returns[mb])
            values = self._distribution_and_value(obs)
            logp = self.actor.get_output_log_prob(actions)
            mu = self.actor.output_mean
            entropy = self.actor.output_entropy.mean()
            with torch.no_grad():
                kl = self.actor.get_kl_divergence(tuple(p[mb] for p in b_dist),
                                                  self.actor.output_distribution_params).mean()
            if self.is_multi_gpu:
                torch.distributed.all_reduce(kl, op=torch.distributed.ReduceOp.SUM)
                kl /= self.gpu_world_size
            self._adapt_learning_rate(kl)

            ratio = torch.exp(logp - old_logp)
            surrogate = torch.max(-adv * ratio, -adv * ratio.clamp(1.0 - self.clip_param, 1.0 + self.clip_param)).mean()
            value_err = (values - returns).square()
            if self.use_clipped_value_loss:
                clipped = old_values + (values - old_values).clamp(-self.clip_param, self.clip_param)
                value_err = torch.max(value_err, (clipped - returns).square())
            value_loss = value_err.mean()
            bounds = bounds_loss(mu, self.cfg.bounds_soft)
            loss = (surrogate + 0.5 * self.value_loss_coef * value_loss - self.entropy_coef * entropy
                    + self.cfg.bounds_loss_coef * bounds)

            self.optimizer.zero_grad()
            loss.backward()
            if self.is_multi_gpu:
                reduce_gradients_in_buckets(self.params, self.gpu_world_size, self.grad_reduce_bucket_mb)
            nn.utils.clip_grad_norm_(self.params, self.max_grad_norm)
            self.optimizer.step()
            sums += torch.stack([surrogate.detach(), value_loss.detach(), bounds.detach(), entropy.detach(), kl])
            num_updates += 1
        st.clear()
        means = (sums / num_updates).tolist()  # one host sync per iteration
        return {"surrogate": means[0], "value": means[1], "bounds": means[2], "entropy": means[3],
                "kl": means[4], "learning_rate": self.learning_rate}

    def _distribution_and_value(self, obs: TensorDict) -> Tensor:
        """Set the actor's distribution for ``obs`` and return the critic's (B, 1) value."""
        if isinstance(self.critic, SharedValueModel):  # shared trunk: one pass for both heads
            return self.actor.update_distribution_and_value(obs)
        self.actor.update_distribution(obs)
        return self.critic(obs)

    def _minibatch_indices(self) -> Iterator[Tensor]:
        total = self.storage.num_envs * self.storage.num_transitions_per_env
        size = total // self.num_mini_batches
        for _ in range(self.num_learning_epochs):
            perm = torch.randperm(total, generator=self.generator, device=self.generator.device).to(self.device)
            yield from perm.view(self.num_mini_batches, size)

    def _adapt_learning_rate(self, kl: Tensor) -> None:
        """rl_games' adaptive rule on this minibatch's KL (KL of the rollout policy vs the current one)."""
        if self.cfg.schedule is not Schedule.ADAPTIVE:
            return
        # one host sync per minibatch, as rsl_rl; the lr is a Python float in the optimizer
        kl_value = float(kl)
        if kl_value > 2.0 * self.desired_kl:
            self.learning_rate = max(self.cfg.lr_min, self.learning_rate / 1.5)
        elif 0.0 < kl_value < 0.5 * self.desired_kl:
            self.learning_rate = min(self.cfg.lr_max, self.learning_rate * 1.5)
        self.set_learning_rate(self.learning_rate)

    def set_learning_rate(self, lr: float) -> None:
        """The learning rate of the next optimizer steps (kept as a Python float, also in the optimizer)."""
        self.learning_rate = float(lr)
        for group in self.optimizer.param_groups:
            group["lr"] = self.learning_rate

    def _normalize(self, values: Tensor) -> Tensor:
        return self.value_normalizer(values) if self.cfg.normalize_value else values

    def _denormalize(self, values: Tensor) -> Tensor:
        return self.value_normalizer.inverse(values) if self.cfg.normalize_value else values

    # ---- state -----------------------------------------------------------------------------

    def save(self) -> dict:
        """Models, optimizer, value normalizer, learning rate and the generator state."""
        state = super().save()
        state["value_normalizer_state_dict"] = self.value_normalizer.state_dict()
        state["learning_rate"] = self.learning_rate
        state["ppo_generator_state"] = self.generator.get_state()
        return state

    def load(self, loaded_dict: dict, load_cfg: dict | None, strict: bool) -> bool:
        """Inverse of :meth:`save`."""
        resumed = super().load(loaded_dict, load_cfg, strict)
        self.value_normalizer.load_state_dict(loaded_dict["value_normalizer_state_dict"])
        self.set_learning_rate(loaded_dict["learning_rate"])
        self.generator.set_state(loaded_dict["ppo_generator_state"].cpu())
        return resumed
