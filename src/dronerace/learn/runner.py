"""The on-policy runner: new random tracks before every rollout, then rollout, returns, PPO update.

:class:`RandomizingRunner` subclasses rsl_rl's ``OnPolicyRunner`` for its construction
(algorithm from config, multi-GPU setup from ``WORLD_SIZE`` / ``RANK`` / ``LOCAL_RANK``) and
replaces ``learn`` by :meth:`RandomizingRunner.iterate`, one iteration at a time, so that run
management lives in :mod:`dronerace.learn.train` (checkpoints, Ctrl-C) and
:mod:`dronerace.learn.run_dir` (lock, logs). The paper's key change to the loop (§III-C
"Environment Randomization", reference §13): ``env.randomize()`` before **every** rollout;
``naive=True`` keeps the first tracks for the whole run (ablation), and ``respawn=True`` with it
still re-spawns every env before every rollout (``env.reset()``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable
from dataclasses import dataclass, field

import torch
from rsl_rl.runners import OnPolicyRunner
from torch import Tensor

from dronerace.env.randomize import drawn_kinds
from dronerace.errors import DroneraceError
from dronerace.learn.config import TrainCfg
from dronerace.learn.encoded_env import LATENT, EncodedEnv
from dronerace.learn.ppo import RacingPPO
from dronerace.world.kind_config import SegmentKind

FIRST_EPISODE_FINISH = "Train/first_episode_finish"
"""Log key: share of the envs whose first episode after randomize() finished, among those whose first
episode ended in the rollout. Unlike ``Episode_Termination/finish`` (a share of all ended episodes),
an env that crashes again and again counts once, so it tracks the success on fresh tracks."""


def kind_finish_key(kind: SegmentKind) -> str:
    """Log key of :data:`FIRST_EPISODE_FINISH` among the envs whose world is of segment kind ``kind``
    (``Train/first_episode_finish/zigzag``); logged with the kinds on, for each kind of a share above 0."""
    return f"{FIRST_EPISODE_FINISH}/{kind.name.lower()}"


ACTOR_GROUPS = (LATENT, "state", "waypoints", "last_action")
"""Policy input groups in the paper's order (latent 64 + state 18 + waypoints 34 + last action 4)."""


def actor_groups(groups: Iterable[str]) -> list[str]:
    """The groups the trained policy (and its critic) reads, in :data:`ACTOR_GROUPS` order, of the env's ``groups``."""
    return [g for g in ACTOR_GROUPS if g in groups]


@dataclass
class IterationStats:
    """What one iteration measured; every value is a plain float (one host sync per iteration)."""

    collect_time: float
    """s spent in the rollout (env + policy), including randomize()."""
    learn_time: float
    """s spent in returns + PPO update."""
    samples: int
    """N * T transitions collected, summed over the distributed ranks."""
    losses: dict[str, float]
    """PPO losses, KL and learning rate."""
    episodes: dict[str, float] = field(default_factory=dict)
    """Episode means over the episodes that ended in this rollout, and the env's extras["log"] means."""


class RandomizingRunner(OnPolicyRunner):
    """rsl_rl OnPolicyRunner whose iterations call ``env.randomize()`` first (unless ``naive``)."""

    alg: RacingPPO

    def __init__(self, env: EncodedEnv, cfg: TrainCfg, generator: torch.Generator, device: str) -> None:
        """Args:
            env: the encoded racing env.
            cfg: the training config.
            generator: policy-init, action-noise and minibatch generator, on ``device``.
            device: torch device of the models.
        """
        obs = env.get_observations()
        actor = actor_groups(obs.keys())
        train_cfg = {"num_steps_per_env": cfg.ppo.num_steps_per_env, "save_interval": cfg.run.save_interval,
                     "obs_groups": {"actor": actor, "critic": actor}, "algorithm": {"class_name": RacingPPO},
                     "actor": {}, "critic": {}, "policy": cfg.policy, "ppo": cfg.ppo, "generator": generator}
        super().__init__(env, train_cfg, log_dir=None, device=device)
        self.naive, self.respawn = cfg.run.naive, cfg.run.respawn
        self._episodes = _EpisodeTracker(env.num_envs, device, self.is_distributed, drawn_kinds(cfg.env))
        self._episodes.restart(self.world_kinds())  # the first rollout flies the worlds drawn before the runner

    def _configure_multi_gpu(self) -> None:
        """rsl_rl's setup (NCCL, ``cuda:LOCAL_RANK``) on GPUs; CPU processes use the gloo backend.

        rsl_rl only knows NCCL; gloo lets torchrun spread a run over CPU processes or nodes, and
        lets the tests run the distributed path (gradient, KL and normalizer all-reduces) here.
        """
        world = int(os.getenv("WORLD_SIZE", "1"))
        if world <= 1 or torch.device(self.device).type != "cpu":
            super()._configure_multi_gpu()
            return
        self.gpu_world_size, self.is_distributed = world, True
        self.gpu_local_rank, self.gpu_global_rank = int(os.getenv("LOCAL_RANK", "0")), int(os.getenv("RANK", "0"))
        self.cfg["multi_gpu"] = {"global_rank": self.gpu_global_rank, "local_rank": self.gpu_local_rank,
                                 "world_size": world}
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend="gloo", rank=self.gpu_global_rank, world_size=world)

    def training_state(self) -> dict:
        """What a checkpoint holds of the learner: models, optimizer, value normalizer, learning rate and
        the policy generator's state (:meth:`RacingPPO.save`)."""
        return self.alg.save()

    def load_training_state(self, state: dict) -> None:
        """Inverse of :meth:`training_state` (``state``: a loaded checkpoint)."""
        self.alg.load(state, None, strict=True)

    def world_kinds(self) -> Tensor | None:
        """(N,) long :class:`SegmentKind` of each env's world, on the policy's device; None with the kinds off."""
        return self.env.segment_kind.to(self.device) if self._episodes.kinds else None

    def renew_worlds(self) -> bool:
        """New tracks and spawns before a rollout (``randomize()``), or only new spawns on the fixed
        tracks (``naive`` with ``respawn``), or nothing (``naive``). Returns whether every env starts
        a new episode."""
        if not self.naive:
            self.env.randomize()
        elif self.respawn:
            self.env.reset()
        return not self.naive or self.respawn

    def iterate(self) -> IterationStats:
        """One PPO iteration: (randomize), rollout of T steps, GAE, update."""
        self.alg.train_mode()
        start = time.perf_counter()
        with torch.inference_mode():
            if self.renew_worlds():
                self._episodes.restart(self.world_kinds())
            obs = self.env.get_observations().to(self.device)
            for _ in range(self.cfg["num_steps_per_env"]):
                actions = self.alg.act(obs)
                obs, rewards, dones, extras = self.env.step(actions.to(self.env.device))
                obs, rewards, dones = obs.to(self.device), rewards.to(self.device), dones.to(self.device)
                self.alg.process_env_step(obs, rewards, dones, extras)
                self._episodes.add(rewards, dones, extras)
            _check_finite(self.alg.storage.rewards)
            sync_device(self.device)
            collect_time = time.perf_counter() - start
            start = time.perf_counter()
            self.alg.compute_returns(obs)
        losses = self.alg.update()
        sync_device(self.device)
        self.current_learning_iteration += 1
        return IterationStats(collect_time, time.perf_counter() - start,
                              self.gpu_world_size * self.env.num_envs * self.cfg["num_steps_per_env"], losses,
                              self._episodes.summary())


class _EpisodeTracker:
    """Device-side sums of finished-episode returns / lengths and of the env's ``extras["log"]``.

    With ``reduce`` (torchrun) the episode counts, returns,
    lengths and first-episode successes (per segment kind too) are summed over the ranks, so that every
    rank's curriculum moves on the same success and the log describes all envs; the env's ``extras["log"]``
    means stay this rank's (their keys differ between ranks: a key appears when an episode ends with it).
    """

    def __init__(self, num_envs: int, device: str, reduce: bool = False,
                 kinds: tuple[SegmentKind, ...] = ()) -> None:
        """Args:
            num_envs: N envs of this rank.
            device: torch device of the sums.
            reduce: sum the counts over the torchrun ranks in :meth:`summary`.
            kinds: the segment kinds whose first-episode success is logged one by one (none: kinds off).
        """
        self.reduce = reduce
        self.kinds = kinds
        self.ret = torch.zeros(num_envs, device=device)
        self.len = torch.zeros(num_envs, device=device)
        self.sums: dict[str, Tensor] = {}
        self.counts: dict[str, int] = {}
        self.finished = torch.zeros(3, device=device)  # episodes, return sum, length sum
        self.first = torch.ones(num_envs, dtype=torch.bool, device=device)
        """(N,) the env's first episode of this rollout has not ended yet."""
        self.first_counts = torch.zeros(2, device=device)  # first episodes ended, finished
        self.kind = torch.zeros(num_envs, dtype=torch.long, device=device)
        """(N,) long :class:`SegmentKind` of each env's world at the last :meth:`restart` (its first episode's)."""
        self.kind_counts = torch.zeros(len(SegmentKind), 2, device=device)  # per kind: first episodes ended, finished

    def restart(self, kind: Tensor | None = None) -> None:
        """randomize() starts new episodes everywhere: drop the partial ones.

        kind: (N,) long :class:`SegmentKind` of the new worlds (needed with ``kinds``), copied: a world
        redrawn when an episode ends changes the env's kind, not its first episode's.
        """
        self.ret.zero_()
        self.len.zero_()
        self.first.fill_(True)
        if self.kinds:
            self.kind.copy_(kind)

    def add(self, rewards: Tensor, dones: Tensor, extras: dict) -> None:
        """Per step: rewards (N,) unscaled, dones (N,)."""
        done = dones.float()
        self.ret += rewards
        self.len += 1.0
        self.finished += torch.stack([done.sum(), (self.ret * done).sum(), (self.len * done).sum()])
        self.ret *= 1.0 - done
        self.len *= 1.0 - done
        finish = extras.get("log", {}).get("Episode_Termination/finish")
        if finish is not None:  # one value per ended env, in env order
            ended = dones.bool()
            finished = torch.zeros_like(done).masked_scatter(
                ended, torch.as_tensor(finish, device=done.device, dtype=done.dtype))
            first = (self.first & ended).float()
            counts = torch.stack((first, first * finished), -1)  # (N, 2): first episode ended, finished
            self.first_counts += counts.sum(0)
            if self.kinds:
                self.kind_counts.index_add_(0, self.kind, counts)
            self.first &= ~ended
        for key, value in extras.get("log", {}).items():
            # the env logs one value per ended episode (K,), or a scalar; weight by element
            value = torch.as_tensor(value, device=self.ret.device, dtype=torch.float32)
            self.sums[key] = self.sums.get(key, 0.0) + value.sum()
            self.counts[key] = self.counts.get(key, 0) + value.numel()

    def summary(self) -> dict[str, float]:
        """Means since the last summary, then reset the sums."""
        if self.reduce:  # one collective of fixed size, in the same order on every rank
            totals = torch.cat((self.finished, self.first_counts, self.kind_counts.flatten()))
            torch.distributed.all_reduce(totals)
            self.finished.copy_(totals[:3])
            self.first_counts.copy_(totals[3:5])
            self.kind_counts.copy_(totals[5:].view_as(self.kind_counts))
        n, ret, length = self.finished.tolist()
        out = {"Train/episodes": n}
        if n > 0:
            out |= {"Train/mean_reward": ret / n, "Train/mean_episode_length": length / n}
        keys = [FIRST_EPISODE_FINISH, *map(kind_finish_key, self.kinds)]
        counts = torch.cat((self.first_counts.unsqueeze(0), self.kind_counts[list(self.kinds)]))  # (1 + K, 2)
        for key, (firsts, first_finished) in zip(keys, counts.tolist(), strict=True):
            if firsts > 0:
                out[key] = first_finished / firsts
        self.first_counts.zero_()
        self.kind_counts.zero_()
        for key, total in self.sums.items():
            if self.counts[key]:
                out[key if "/" in key.strip("/") else f"Episode/{key.strip('/')}"] = float(total) / self.counts[key]
        self.sums.clear()
        self.counts.clear()
        self.finished.zero_()
        return out


def _check_finite(rewards: Tensor) -> None:
    if not torch.isfinite(rewards).all():
        raise DroneraceError("the env returned non-finite rewards during the rollout")


def sync_device(device: str) -> None:
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize()
