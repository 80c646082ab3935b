"""Train Stable-Baselines3 PPO on the batched dronerace env (the obstacle-free ``state`` task).

    pip install -e ".[sb3]"
    OMP_NUM_THREADS=1 python examples/sb3_ppo.py --steps 12500000 --num-envs 256 --compile --out runs/sb3-state

All N envs step together in one :class:`~dronerace.env.gym_vector.RacingVectorEnv` (one process),
seen by SB3 through :class:`~dronerace.env.sb3_vec_env.Sb3VecEnv`; every episode flies a fresh
random segment. Training stops after ``--steps`` env steps (without it, after ``--minutes`` of wall
time), logging one line per rollout to ``OUT/curve.jsonl`` (:class:`LearningCurve`); the model is saved to ``OUT/model.zip`` and the deterministic policy then flies one episode on each
of ``--eval-episodes`` fresh segments (a seed training never drew), the first-episode outcome that
``benchmarks/train.py`` reports as success.

Plain SB3 PPO with the recipe's sizes only learns to hover here (0 % success after 30 min). What
the shipped rsl_rl recipe (``configs/train/state.yaml``) has and SB3 lacks is added below, each
piece in its own class: time-outs treated as failures, rsl_rl's per-minibatch KL-adaptive learning
rate, a shared actor-critic trunk, a value head on normalized returns and advantages normalized
over the whole rollout; SB3's value clip is left off (it keeps only the clipped error). With the
clip and per-minibatch advantages (the two changes were measured together) every seed broke out of
hovering 2-4 M env steps later and two of three missed 80 % success at 12.5 M (docs/gymnasium.md).
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import MultiInputActorCriticPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, CombinedExtractor
from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor

from dronerace.app.fly import fly
from dronerace.env.gym_adapter import observation_space, to_numpy
from dronerace.env.gym_vector import RacingVectorEnv
from dronerace.env.sb3_vec_env import Sb3VecEnv
from dronerace.gym import env_cfg

EVAL_SEED = 987_654_321
"""Seed of the evaluation segments (training draws from ``--seed``)."""


class ScaledReward(VecEnvWrapper):
    """Rewards times a constant, as the rsl_rl recipe trains (``ppo.reward_scale``: 0.1). With the
    normalized value and advantages below the scale cancels out of the losses; SB3's logged episode
    rewards (``VecMonitor``, inside this wrapper) stay unscaled."""

    def __init__(self, venv, scale: float):
        super().__init__(venv)
        self.scale = scale

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, reward, dones, infos = self.venv.step_wait()
        return obs, reward * self.scale, dones, infos


class TimeOutsAsFailures(VecEnvWrapper):
    """Time-outs end the return like crashes (rsl_rl's ``ppo.bootstrap_time_outs: false``): the env
    charges a time-out as a failure (reward -10), so SB3 must not add gamma * V(final obs) to it."""

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, reward, dones, infos = self.venv.step_wait()
        for info in infos:
            info.pop("TimeLimit.truncated", None)
        return obs, reward, dones, infos


class SharedTrunk(BaseFeaturesExtractor):
    """The Dict observation concatenated, then one ELU MLP under both the action and the value head
    (the recipe's actor-critic, rl_games ``separate: False``; SB3's ``net_arch`` builds two MLPs)."""

    def __init__(self, observation_space, hidden: tuple[int, ...] = (256, 128, 128, 64)):
        super().__init__(observation_space, features_dim=hidden[-1])
        self.concat = CombinedExtractor(observation_space)
        layers, width = [], self.concat.features_dim
        for h in hidden:
            layers += [torch.nn.Linear(width, h), torch.nn.ELU()]
            width = h
        self.mlp = torch.nn.Sequential(*layers)

    def forward(self, obs):
        return self.mlp(self.concat(obs))


class NormalizedValuePolicy(MultiInputActorCriticPolicy):
    """rl_games' ``normalize_value``: the value head predicts returns normalized by their running
    mean and std. Rollouts (``forward``, ``predict_values``) get de-normalized values, so GAE works
    in return units; the update (``evaluate_actions``) stays normalized and meets normalized returns."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.register_buffer("return_stats", torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64))  # mean, var, n

    def normalize_rollout(self, buffer) -> None:
        """Merge the rollout's returns into the running statistics, then normalize the rollout's
        returns and values in place (before the update reads them)."""
        mean, var, count = self.return_stats.tolist()
        n, batch_mean, batch_var = buffer.returns.size, float(buffer.returns.mean()), float(buffer.returns.var())
        delta, total = batch_mean - mean, count + n
        mean += delta * n / total
        var = (var * count + batch_var * n + delta**2 * count * n / total) / total
        self.return_stats.copy_(torch.tensor([mean, var, total], dtype=torch.float64))
        std = (var + 1e-5) ** 0.5
        buffer.returns = ((buffer.returns - mean) / std).astype(np.float32)
        buffer.values = ((buffer.values - mean) / std).astype(np.float32)

    def _denormalize(self, values: torch.Tensor) -> torch.Tensor:
        mean, var, _ = self.return_stats.tolist()
        return values * (var + 1e-5) ** 0.5 + mean

    def forward(self, obs, deterministic: bool = False):
        actions, values, log_prob = super().forward(obs, deterministic)
        return actions, self._denormalize(values), log_prob

    def predict_values(self, obs):
        return self._denormalize(super().predict_values(obs))


class RecipePPO(PPO):
    """SB3 PPO with rsl_rl's adaptive learning rate, applied as rsl_rl applies it, before every
    minibatch step: the exact KL between the rollout policy's Gaussian and the current one on that
    minibatch, KL(old || new) summed over the 4 action dims and averaged over the minibatch, sets
    lr / 1.5 if KL > 2 desired_kl and lr * 1.5 if KL < desired_kl / 2, kept in [lr_min, lr_max].
    Measured: a fixed lr 1e-3 (SB3's only built-in choice besides a progress schedule) only hovers,
    and SB3's sampled ``approx_kl`` estimator in this rule spikes on a few tail actions, so the lr
    ratchets down to lr_min for the rest of an update (docs/gymnasium.md, issue 38). With
    :class:`NormalizedValuePolicy` it also normalizes each rollout; it normalizes the advantages over
    the whole rollout (rsl_rl) before SB3's update (built with ``normalize_advantage=False``)."""

    def __init__(self, *args, desired_kl: float = 0.016, lr_min: float = 1e-6, lr_max: float = 1e-2, **kwargs):
        self.desired_kl, self.lr_min, self.lr_max = desired_kl, lr_min, lr_max
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        self.lr = self.lr_schedule(1.0)
        self.rollout_policy = copy.deepcopy(self.policy).requires_grad_(False)  # loaded in train()
        self.kls: list[float] = []
        evaluate = self.policy.evaluate_actions

        def evaluate_and_adapt_lr(obs, actions):  # PPO.train calls it once per minibatch, before the step
            values, log_prob, entropy = evaluate(obs, actions)
            with torch.no_grad():
                old = self.rollout_policy.get_distribution(obs).distribution
                new = self.policy.get_distribution(obs).distribution
                kl = float(torch.distributions.kl_divergence(old, new).sum(-1).mean())
            self.kls.append(kl)
            if kl > 2.0 * self.desired_kl:
                self.lr = max(self.lr / 1.5, self.lr_min)
            elif kl < 0.5 * self.desired_kl:
                self.lr = min(self.lr * 1.5, self.lr_max)
            for group in self.policy.optimizer.param_groups:
                group["lr"] = self.lr
            return values, log_prob, entropy

        self.policy.evaluate_actions = evaluate_and_adapt_lr

    def _update_learning_rate(self, optimizers) -> None:
        self.logger.record("train/learning_rate", self.lr)  # the lr is set per minibatch above

    def train(self) -> None:
        if isinstance(self.policy, NormalizedValuePolicy):
            self.policy.normalize_rollout(self.rollout_buffer)
        advantages = self.rollout_buffer.advantages  # over the whole rollout, as rsl_rl (SB3: per minibatch)
        self.rollout_buffer.advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        self.rollout_policy.load_state_dict(self.policy.state_dict())  # the policy that collected the rollout
        self.kls = []
        super().train()
        self.logger.record("train/kl_exact", float(np.mean(self.kls)))
        self.logger.record("train/kl_exact_max", float(np.max(self.kls)))


class WallClock(BaseCallback):
    """Stops training once ``seconds`` of wall time have passed."""

    def __init__(self, seconds: float):
        super().__init__()
        self.deadline = time.monotonic() + seconds

    def _on_step(self) -> bool:
        return time.monotonic() < self.deadline


class LearningCurve(BaseCallback):
    """Appends one JSON line per rollout to ``path``: the env steps so far, the wall seconds, the
    machine's 1-minute load average, and the episodes that ended during the rollout (the stochastic
    policy): their count, finish share, mean return (unscaled, from ``VecMonitor``) and mean length
    in steps. ``scripts/sb3_curves.py`` turns three runs' logs into docs/gymnasium.md's table."""

    def __init__(self, path: Path):
        super().__init__()
        self.path, self.start = path, time.monotonic()
        self.returns: list[float] = []
        self.lengths: list[int] = []
        self.successes: list[bool] = []

    def _on_training_start(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.path.write_text("")

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            if "episode" in info:
                self.returns.append(info["episode"]["r"])
                self.lengths.append(info["episode"]["l"])
                self.successes.append(info["is_success"])
        return True

    def _on_rollout_end(self) -> None:
        n = len(self.returns)
        row = {"env_steps": int(self.num_timesteps), "wall_s": round(time.monotonic() - self.start, 1),
               "load_1min": round(os.getloadavg()[0], 2), "episodes": n,
               "success": float(np.mean(self.successes)) if n else None,
               "return_mean": float(np.mean(self.returns)) if n else None,
               "length_mean": float(np.mean(self.lengths)) if n else None}
        with self.path.open("a") as f:
            f.write(json.dumps(row) + "\n")
        self.returns, self.lengths, self.successes = [], [], []


def success_on_fresh_segments(model: PPO, cfg, episodes: int) -> dict[str, float]:
    """Shares of first episodes (one per fresh segment, ``dronerace.app.fly.fly``) that finish, crash or time out."""
    space = observation_space(cfg)

    def policy(obs) -> torch.Tensor:
        action, _ = model.predict(to_numpy(obs, space), deterministic=True)
        return torch.from_numpy(action)

    reasons = np.array(fly(cfg, policy, episodes, "cpu", EVAL_SEED).reason)
    return {"success": float((reasons == "finish").mean()),
            "crash": float(np.isin(reasons, ["collision", "out_of_bounds"]).mean()),
            "timeout": float((reasons == "timeout").mean())}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0, help="wall-clock training budget")
    parser.add_argument("--steps", type=int, default=None,
                        help="stop after this many env steps instead (no wall-clock limit: the result then does "
                             "not depend on the machine's load)")
    parser.add_argument("--num-envs", type=int, default=256, help="envs stepped together")
    parser.add_argument("--n-steps", type=int, default=160, help="PPO rollout length per env")
    parser.add_argument("--lr", type=float, default=1e-3, help="initial Adam learning rate (then KL-adaptive)")
    parser.add_argument("--compile", action="store_true",
                        help="torch.compile the physics (sim.compile: ~3x env-steps/s; the first step compiles, "
                             "up to ~2 min with a cold cache)")
    parser.add_argument("--eval-episodes", type=int, default=256, help="fresh segments flown at the end")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1,
                        help="torch CPU threads (default 1: a second spin-waits and collapses beside any other busy "
                             "process; docs/gymnasium.md, *Threads*)")
    parser.add_argument("--out", type=Path, default=Path("runs/sb3-state"), help="run directory")
    args = parser.parse_args(argv)
    if args.threads < 1:
        parser.error(f"--threads must be >= 1, got {args.threads}")
    torch.set_num_threads(args.threads)

    cfg = env_cfg("state", **{"sim.compile": args.compile})
    envs = TimeOutsAsFailures(ScaledReward(VecMonitor(Sb3VecEnv(RacingVectorEnv(cfg, args.num_envs, seed=args.seed))),
                                           0.1))
    batch = args.num_envs * args.n_steps
    # non-default SB3 settings, each the shipped rsl_rl state recipe's:
    model = RecipePPO(
        NormalizedValuePolicy, envs,
        n_steps=args.n_steps,                 # 256 envs x 160 steps per update
        batch_size=max(batch // 4, 1),        # 4 minibatches ...
        n_epochs=5,                           # ... times 5 epochs
        learning_rate=args.lr,                # the start; RecipePPO adapts it per minibatch
        vf_coef=1.0,                          # SB3: coef * MSE; rl_games critic_coef 2: 2 * 0.5 * MSE
        clip_range_vf=None,                   # SB3's clip keeps only the clipped error (no gradient past the clip)
        normalize_advantage=False,            # RecipePPO.train normalizes over the whole rollout instead
        max_grad_norm=1.0,                    # one global gradient-norm clip at 1
        policy_kwargs={"features_extractor_class": SharedTrunk,  # shared 256-128-128-64 ELU trunk
                       "net_arch": [],                           # heads straight on the trunk
                       "log_std_init": -1.0,                     # std 0.37 at start (std 1 only hovers)
                       "ortho_init": False},                     # PyTorch's default init, as the recipe
        seed=args.seed, device="cpu", verbose=1)  # gamma 0.99, lambda 0.95, clip 0.2, ent_coef 0: SB3's defaults
    start = time.monotonic()
    callbacks = [LearningCurve(args.out / "curve.jsonl")] + ([] if args.steps else [WallClock(args.minutes * 60)])
    model.learn(total_timesteps=args.steps or 10**12, callback=callbacks, progress_bar=False)
    train_s = time.monotonic() - start
    model.save(args.out / "model.zip")
    envs.close()
    result = {"seed": args.seed, "env_steps": int(model.num_timesteps), "train_minutes": round(train_s / 60, 2),
              "torch_threads": torch.get_num_threads(), "num_envs": args.num_envs,
              "eval_episodes": args.eval_episodes,
              **success_on_fresh_segments(model, env_cfg("state"), args.eval_episodes)}  # eager: no recompile
    (args.out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
