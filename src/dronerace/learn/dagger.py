"""DAgger: distil a trained teacher (e.g. the privileged ``geometry`` policy) into a deployable student.

:class:`DaggerRunner` replaces PPO's iteration of :class:`~dronerace.learn.runner.RandomizingRunner`
and keeps everything else (the actor, the optimizer, the checkpoint format, new tracks before
every rollout, the density curriculum), so a student checkpoint loads, resumes, warm-starts and
evaluates like any PPO checkpoint. One iteration:

1. ``randomize()``; the teacher flies a share beta of the envs (random, from the policy
   generator; beta = ``teacher_share * share_decay ** iteration``, at least ``share_min``), the
   student (its mean action) the others;
2. the teacher labels every frame of every env: its action on that frame's observation;
3. ``ppo.num_learning_epochs`` passes of ``ppo.minibatch_size`` samples regress the student's mean
   action onto the labels (mean squared error summed over the 4 actions; the rollout is the whole
   dataset, so a resume continues exactly).

Logged per iteration: ``Loss/imitation``, ``Student/action_gap`` (mean ||a_student - a_teacher||
on the frames the student flew), ``Student/teacher_share``, and the first-episode success of each
pilot on the same fresh tracks: ``Train/first_episode_finish`` (= ``Student/first_episode_finish``,
the student flying alone; the curriculum follows it) and ``Teacher/first_episode_finish``.
"""

from __future__ import annotations

import time
from pathlib import Path

import torch
from tensordict import TensorDict
from torch import Tensor, nn

from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import load_checkpoint
from dronerace.learn.config import DaggerCfg, TrainCfg
from dronerace.learn.encoded_env import LATENT, EncodedEnv
from dronerace.learn.policy import Policy, policy_from_state
from dronerace.learn.runner import FIRST_EPISODE_FINISH, IterationStats, RandomizingRunner, sync_device

STUDENT_FIRST_EPISODE_FINISH = "Student/first_episode_finish"
"""Log key: :data:`FIRST_EPISODE_FINISH` of the envs the student flew (the student flying alone)."""


def teacher_share(cfg: DaggerCfg, iteration: int) -> float:
    """beta, the share of envs the teacher flies in iteration ``iteration`` (0-based)."""
    return max(cfg.share_min, cfg.teacher_share * cfg.share_decay ** iteration)


def load_teacher(spec: str, obs: TensorDict, device: str) -> Policy:
    """The teacher's deterministic policy, checked against the student env's observation ``obs``.

    Raises:
        DroneraceError: missing or unreadable checkpoint, a teacher that reads depth, or a group
            the env does not produce (or produces at another width).
    """
    path = Path(spec)
    if not path.exists():
        raise DroneraceError(f"dagger.teacher: {spec} not found; train a teacher first "
                             "(`dronerace train --config teacher --run-dir runs/teacher`) or pass dagger.teacher=PATH")
    state = load_checkpoint(path, device)
    teacher = policy_from_state(state, spec, device)
    if teacher.encoder is not None or LATENT in teacher.groups:
        raise DroneraceError(f"dagger.teacher: {spec} reads the depth image; a teacher must fly without a camera "
                             "(e.g. the `teacher` preset's privileged geometry)")
    dims = state["obs_dims"]
    for group in teacher.groups:
        have = int(obs[group].shape[-1]) if group in obs else None
        if have != dims[group]:
            got = "no such group" if have is None else f"width {have}"
            raise DroneraceError(f"dagger.teacher: {spec} reads {group!r} of width {dims[group]}, the env gives "
                                 f"{got}; set the env's obs like the teacher's (e.g. env.obs.geometry)")
    return teacher.requires_grad_(False)


class DaggerRunner(RandomizingRunner):
    """RandomizingRunner whose iteration is a DAgger round instead of a PPO update."""

    def __init__(self, env: EncodedEnv, cfg: TrainCfg, generator: torch.Generator, device: str) -> None:
        super().__init__(env, cfg, generator, device)
        if self.is_distributed:
            raise DroneraceError("dagger.teacher: a DAgger run trains in one process (no torchrun)")
        self.dagger = cfg.dagger
        self.teacher = load_teacher(cfg.dagger.teacher, env.get_observations().to(device), device)
        self.epochs, self.minibatch = cfg.ppo.num_learning_epochs, cfg.ppo.minibatch_size
        self.alg.set_learning_rate(cfg.dagger.learning_rate)

    def iterate(self) -> IterationStats:
        """One DAgger round: (randomize), mixed rollout labelled by the teacher, regression."""
        self.alg.train_mode()
        actor, n = self.alg.actor, self.env.num_envs
        share = teacher_share(self.dagger, self.current_learning_iteration)
        start = time.perf_counter()
        generator = self.alg.generator
        with torch.inference_mode():
            self.renew_worlds()
            teacher_flies = torch.zeros(n, dtype=torch.bool, device=self.device)
            teacher_flies[torch.randperm(n, generator=generator, device=generator.device)
                          [:round(share * n)].to(self.device)] = True
            self._episodes.restart(teacher_flies)  # always: the pilots change every rollout
            student = (~teacher_flies).float()
            obs = self.env.get_observations().to(self.device)
            inputs, labels = [], []
            gap = torch.zeros(2, device=self.device)  # sum of ||a_s - a_t|| over student frames, frames
            for _ in range(self.cfg["num_steps_per_env"]):
                label = self.teacher(obs).clamp(-1.0, 1.0)  # the env clips what it flies
                own = actor(obs)
                inputs.append(obs.select(*actor.obs_groups))
                labels.append(label)
                gap += torch.stack([((own - label).norm(dim=-1) * student).sum(), student.sum()])
                actions = torch.where(teacher_flies.unsqueeze(-1), label, own)
                obs, rewards, dones, extras = self.env.step(actions.to(self.env.device))
                obs, rewards, dones = obs.to(self.device), rewards.to(self.device), dones.to(self.device)
                self._episodes.add(rewards, dones, extras)
            sync_device(self.device)
        collect_time = time.perf_counter() - start
        start = time.perf_counter()
        # clones outside inference mode: the regression backpropagates through the actor on them
        loss = self._regress(torch.cat(inputs).clone(), torch.cat(labels).clone())
        sync_device(self.device)
        self.current_learning_iteration += 1
        episodes = self._episodes.summary()
        gap_sum, frames = gap.tolist()
        episodes |= {"Student/teacher_share": share,
                     **({"Student/action_gap": gap_sum / frames} if frames else {}),
                     **({STUDENT_FIRST_EPISODE_FINISH: episodes[FIRST_EPISODE_FINISH]}
                        if FIRST_EPISODE_FINISH in episodes else {})}
        return IterationStats(collect_time, time.perf_counter() - start, len(labels) * n,
                              {"imitation": loss, "learning_rate": self.alg.learning_rate}, episodes)

    def _regress(self, inputs: TensorDict, labels: Tensor) -> float:
        """Minibatch MSE of the student's mean action on the teacher's labels; returns the mean loss."""
        actor, total, generator = self.alg.actor, labels.shape[0], self.alg.generator
        losses = []  # TrainCfg.check makes ppo.minibatch_size divide the N * T frames
        for _ in range(self.epochs):
            perm = torch.randperm(total, generator=generator, device=generator.device).to(self.device)
            for mb in perm.view(-1, self.minibatch):
                actor.update_distribution(inputs[mb])  # (its mean; the logged std reads the distribution)
                loss = (actor.distribution.mean - labels[mb]).square().sum(-1).mean()
                self.alg.optimizer.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(self.alg.params, self.alg.max_grad_norm)
                self.alg.optimizer.step()
                losses.append(loss.detach())
        return float(torch.stack(losses).mean())
