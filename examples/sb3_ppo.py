"""Train Stable-Baselines3 PPO on the batched dronerace env (the obstacle-free ``state`` task).

    pip install -e ".[sb3]"
    python examples/sb3_ppo.py --minutes 30 --num-envs 256 --compile --out runs/sb3-state

All N envs step together in one :class:`~dronerace.env.gym_vector.RacingVectorEnv` (one process),
seen by SB3 through :class:`~dronerace.env.sb3_vec_env.Sb3VecEnv`; every episode flies a fresh
random segment. Training stops after ``--minutes`` of wall time (or ``--steps`` env steps); the
model is saved to ``OUT/model.zip`` and the deterministic policy then flies one episode on each
of ``--eval-episodes`` fresh segments (a seed training never drew) with ``dronerace.env.fly.fly``,
the first-episode outcome that ``benchmarks/train.py`` reports as success.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor

from dronerace.env.fly import fly
from dronerace.env.gym_adapter import observation_space, to_numpy
from dronerace.env.gym_vector import RacingVectorEnv
from dronerace.env.racing_env import RacingEnv
from dronerace.env.sb3_vec_env import Sb3VecEnv
from dronerace.gym import env_cfg

EVAL_SEED = 987_654_321
"""Seed of the evaluation segments (training draws from ``--seed``)."""


class ScaledReward(VecEnvWrapper):
    """Rewards times a constant, as the rsl_rl recipe trains (``ppo.reward_scale``: 0.1): the value
    targets stay O(1), so the value loss does not swamp the policy's share of the clipped gradient."""

    def __init__(self, venv, scale: float):
        super().__init__(venv)
        self.scale = scale

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, reward, dones, infos = self.venv.step_wait()
        return obs, reward * self.scale, dones, infos


class WallClock(BaseCallback):
    """Stops training once ``seconds`` of wall time have passed."""

    def __init__(self, seconds: float):
        super().__init__()
        self.deadline = time.monotonic() + seconds

    def _on_step(self) -> bool:
        return time.monotonic() < self.deadline


def success_on_fresh_segments(model: PPO, cfg, episodes: int) -> dict[str, float]:
    """Shares of first episodes (one per fresh segment) that finish, crash or time out."""
    space = observation_space(cfg)

    def act(env: RacingEnv, obs) -> torch.Tensor:
        action, _ = model.predict(to_numpy(obs, space), deterministic=True)
        return torch.from_numpy(action).to(env.device)

    reasons = np.array(fly(cfg, act, episodes, "cpu", EVAL_SEED).reason)
    return {"success": float((reasons == "finish").mean()),
            "crash": float(np.isin(reasons, ["collision", "out_of_bounds"]).mean()),
            "timeout": float((reasons == "timeout").mean())}


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0, help="wall-clock training budget")
    parser.add_argument("--steps", type=int, default=None, help="stop after this many env steps instead")
    parser.add_argument("--num-envs", type=int, default=256, help="envs stepped together")
    parser.add_argument("--n-steps", type=int, default=160, help="PPO rollout length per env")
    parser.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate")
    parser.add_argument("--compile", action="store_true",
                        help="torch.compile the physics (sim.compile: ~3x env-steps/s; the first step compiles, "
                             "up to ~2 min with a cold cache)")
    parser.add_argument("--eval-episodes", type=int, default=256, help="fresh segments flown at the end")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("runs/sb3-state"), help="run directory")
    args = parser.parse_args(argv)

    cfg = env_cfg("state", **{"sim.compile": args.compile})
    envs = ScaledReward(VecMonitor(Sb3VecEnv(RacingVectorEnv(cfg, args.num_envs, seed=args.seed))), 0.1)
    batch = args.num_envs * args.n_steps
    # the shipped rsl_rl state recipe's sizes: 256 envs x 160 steps, 5 epochs of 4 minibatches, ELU
    # trunk, std 0.37 at start, rewards x 0.1, value loss x 2, gradient norm clipped at 1
    model = PPO("MultiInputPolicy", envs, n_steps=args.n_steps, batch_size=max(batch // 4, 1), n_epochs=5,
                learning_rate=args.lr, gamma=0.99, gae_lambda=0.95, clip_range=0.2, ent_coef=0.0,
                vf_coef=2.0, max_grad_norm=1.0,
                policy_kwargs={"net_arch": [256, 128, 128, 64], "activation_fn": torch.nn.ELU, "log_std_init": -1.0},
                seed=args.seed, device="cpu", verbose=1)
    start = time.monotonic()
    model.learn(total_timesteps=args.steps or 10**12, callback=WallClock(args.minutes * 60), progress_bar=False)
    train_s = time.monotonic() - start
    args.out.mkdir(parents=True, exist_ok=True)
    model.save(args.out / "model.zip")
    envs.close()
    result = {"env_steps": int(model.num_timesteps), "train_minutes": round(train_s / 60, 2),
              "num_envs": args.num_envs, "eval_episodes": args.eval_episodes,
              **success_on_fresh_segments(model, env_cfg("state"), args.eval_episodes)}  # eager: no recompile
    (args.out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
