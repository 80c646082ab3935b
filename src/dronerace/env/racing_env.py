"""``RacingEnv``: the batched racing POMDP (paper §III-B), the thin owner that calls the pure terms in order.

One env step holds the AETR action for ``cfg.sim.substeps`` physics substeps (10 x 4 ms = 25 Hz).
Per step: physics -> exact collision and out-of-bounds at every substep -> waypoint passing on every
substep segment -> terminations -> rewards -> reset of ended envs (same track) -> observations.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import replace
import torch
from tensordict import TensorDict
from torch import Tensor

from dronerace.env import observations as obs
from dronerace.env.config import EnvCfg
from dronerace.env.gates import advance_targets, path_segments, segment_crossings
from dronerace.env.randomize import new_worlds
from dronerace.env.resets import safe_init
from dronerace.env.rewards import TERMS, RewardInputs, weighted_terms
from dronerace.env.terminations import Terminations, first_substep, resolve, valid_segments
from dronerace.errors import DroneraceError
from dronerace.sensors.camera import DepthCamera, render_depth
from dronerace.sensors.pinhole import camera_pose_w, sample_mounts
from dronerace.sim.device import resolve_device
from dronerace.sim.frames import quat_rotate_inv
from dronerace.sim.quadrotor import Quadrotor
from dronerace.sim.state import StepTrace
from dronerace.world.collision import collides_along, out_of_bounds
from dronerace.world.distance import drone_clearance
from dronerace.world.world import World

TIMED_SECTIONS = ("physics", "collision", "waypoints", "reward", "reset", "render", "observation")
"""Names of the step sections measured when ``RacingEnv.profile`` is on."""


class RacingEnv:
    """N racing drones, each on its own track, stepped together on one device.

    Attributes read by the adapters: ``num_envs``, ``num_actions`` (4), ``max_episode_length``,
    ``episode_length_buf`` (N,) long, ``device``, ``cfg``.

    Two switches serve the Gymnasium and Stable-Baselines3 adapters (both off for rsl_rl training):
    ``world_per_episode`` gives an env whose episode ends inside :meth:`step` a new world, camera
    mount and (if enabled) dynamics, as :meth:`randomize` does, instead of a re-spawn on its current
    track (a Gymnasium ``reset`` is a new track); ``keep_final_obs`` stores the ended envs' last
    observations, taken before their reset, in ``final_obs``.
    """

    num_actions = obs.ACTION_DIM

    def __init__(self, cfg: EnvCfg, num_envs: int, device: str | torch.device = "cpu", seed: int = 0, *,
                 world_per_episode: bool = False, keep_final_obs: bool = False):
        if not isinstance(cfg, EnvCfg):
            raise DroneraceError(f"RacingEnv: cfg must be an EnvCfg, got {type(cfg).__name__}")
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise DroneraceError(f"RacingEnv: num_envs must be a positive integer, got {num_envs!r}")
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise DroneraceError(f"RacingEnv: seed must be an integer, got {seed!r}")
        self.cfg = cfg
        self.num_envs = num_envs
        self.world_per_episode = world_per_episode
        self.keep_final_obs = keep_final_obs
        self.device = resolve_device(device)
        self.max_episode_length = cfg.episode.max_steps
        self.generator = torch.Generator(device=self.device).manual_seed(seed)
        self.quad = Quadrotor(cfg.sim, num_envs, self.device, self.generator)
        self.world = new_worlds(cfg, num_envs, self.generator, self.device)
        self.num_tracked = self.world.waypoints.num_waypoints - 1
        self.camera = DepthCamera(cfg.camera) if cfg.obs.camera else None
        self.mount_pos_b, self.mount_tilt = sample_mounts(cfg.camera, num_envs, self.generator, self.device)
        self.profile = False
        self.timings = dict.fromkeys(TIMED_SECTIONS, 0.0)
        """s, accumulated per section while ``profile`` is True."""

        n, dev = num_envs, self.device
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=dev)
        self.spawn_pos_w = torch.zeros(n, 3, device=dev)
        self.target = torch.ones(n, dtype=torch.long, device=dev)
        self.target_dist = torch.zeros(n, device=dev)
        self.last_action = torch.zeros(n, obs.ACTION_DIM, device=dev)
        self.episode_sums = {name: torch.zeros(n, device=dev) for name in TERMS}
        self.spawn_fallbacks = torch.zeros(n, dtype=torch.long, device=dev)
        """(N,) resets whose spawn collided on every draw and fell back to waypoint 0's centre."""
        self.last_trace: StepTrace | None = None
        """The physics substeps of the latest step (for recorders and plots)."""
        self.last_passed = torch.zeros(n, dtype=torch.long, device=dev)
        """(N,) waypoints passed in the latest step (before the reset of ended envs)."""
        self.last_terminations: Terminations | None = None
        """Why each env ended in the latest step."""
        self.final_obs: TensorDict | None = None
        """With ``keep_final_obs``: the observations of the envs that ended in the latest step, before
        their reset, batch [K] in ascending env order (``done.nonzero()``); None when none ended."""
        self._all = torch.arange(n, device=dev)
        self._corners_w = self.world.waypoints.corners_w()
        self._solid = _has_solids(self.world)
        self._safe_action = torch.tensor(cfg.sim.safe_action, device=dev)
        self._reset_envs(self._all)
        self._obs = self._observe()

    # ------------------------------------------------------------------ public API

    def get_observations(self) -> TensorDict:
        """The current observation groups, batch size [N] (see docs/env.md for the layout)."""
        return self._obs

    @torch.no_grad()
    def step(self, actions: Tensor) -> tuple[TensorDict, Tensor, Tensor, dict]:
        """Apply one AETR action per env for one policy step; ended envs are reset on their track.

        Args:
            actions: (N, 4) AETR in [-1, 1] (clamped). An env whose action has a NaN/inf ends its
                episode with the reason ``invalid_action``; the other envs' current episodes are
                unaffected (their later spawns come from the one shared generator).

        Returns:
            observations (TensorDict [N]), rewards (N,), dones (N,) bool, extras with
            ``time_outs`` (N,) bool and ``log`` (Episode_Reward/<term> and
            Episode_Termination/<reason> of the episodes that ended this step).
        """
        self._check_actions(actions)
        finite = actions.isfinite().all(dim=-1)
        act = torch.where(finite.unsqueeze(-1), actions, self._safe_action).clamp(-1.0, 1.0).float()
        wps = self.world.waypoints
        with self._timed("physics"):
            trace = self.quad.step(act)
        with self._timed("collision"):
            hit_substep, oob_substep = self._crash_substeps(trace)
        num_sub = trace.pos_w.shape[1]
        with self._timed("waypoints"):
            crossed = segment_crossings(*path_segments(trace.prev_pos_w, trace.pos_w), wps.pos_w, wps.quat_w,
                                        wps.width, wps.height)
            valid = valid_segments(torch.minimum(hit_substep, oob_substep), num_sub)
            target, passed = advance_targets(crossed, self.target, valid, self.num_tracked)
        self.episode_length_buf += 1
        terms = resolve(hit_substep, oob_substep, ~finite, target >= self.num_tracked,
                        self.episode_length_buf, self.max_episode_length, num_sub)
        with self._timed("reward"):
            inputs = self._reward_inputs(trace.pos_w[:, -1], trace.quat_w[:, -1], trace.vel_w[:, -1],
                                         target, passed, act, terms)
            weighted = weighted_terms(inputs, self.cfg.rewards)
            reward = torch.stack(list(weighted.values())).sum(0)
            for name, value in weighted.items():
                self.episode_sums[name] += value
        self.target, self.target_dist, self.last_action = target, inputs.target_dist, act
        self.last_trace, self.last_passed, self.last_terminations = trace, passed, terms
        done = terms.done
        ended = done.nonzero().squeeze(-1)  # the one host sync per step
        self.final_obs = self._observe(ended) if self.keep_final_obs and ended.numel() else None
        with self._timed("reset"):
            log = self._episode_log(ended, terms)
            if ended.numel():
                if self.world_per_episode:
                    self._draw_worlds(ended)
                self._reset_envs(ended)
        self._obs = self._observe()
        return self._obs, reward, done, {"time_outs": terms.timeout, "log": log}

    @torch.no_grad()
    def reset(self, env_ids: Tensor | None = None) -> TensorDict:
        """Re-spawn ``env_ids`` ((K,) long; all if None) on their current tracks; others are untouched."""
        ids = self._check_ids(env_ids)
        self._reset_envs(ids)
        self._obs = self._observe()
        return self._obs

    @torch.no_grad()
    def randomize(self, env_ids: Tensor | None = None) -> TensorDict:
        """New tracks and obstacles (segment mode), camera mounts and, if enabled, dynamics, then reset.

        The training loop calls this before every rollout (paper §III-C). In track mode the track
        stays; mounts, dynamics and spawns are re-drawn.
        """
        ids = self._check_ids(env_ids)
        self._draw_worlds(ids)
        return self.reset(ids)

    def set_obstacle_density(self, density_scale: tuple[float, float]) -> None:
        """Thin the obstacle counts of the worlds drawn by later ``randomize()`` calls by u ~ U(lo, hi) per env.

        The env keeps its own copy of the config, so the caller's ``EnvCfg`` is not changed.
        """
        obstacles = replace(self.cfg.world.obstacles, density_scale=tuple(density_scale))
        self.cfg = replace(self.cfg, world=replace(self.cfg.world, obstacles=obstacles))

    def seed(self, seed: int) -> None:
        """Restart the env's random stream (tracks, spawns, mounts, dynamics)."""
        self.generator.manual_seed(seed)

    def close(self) -> None:
        """Release the renderer's worker threads."""
        if self.camera is not None:
            self.camera.close()

    # ------------------------------------------------------------------ internals

    def _crash_substeps(self, trace: StepTrace) -> tuple[Tensor, Tensor]:
        """First substep in contact and first substep out of bounds, each (N,) long, S = none."""
        n, num_sub = trace.pos_w.shape[:2]
        outside = out_of_bounds(trace.pos_w.reshape(-1, 3), self.world.bounds_lo_w.repeat_interleave(num_sub, 0),
                                self.world.bounds_hi_w.repeat_interleave(num_sub, 0)).view(n, num_sub)
        if not self._solid:  # nothing to touch in any env (e.g. the obstacle-free state task)
            # a non-finite pose still ends the episode, as collides_along would report it
            bad = ~(trace.pos_w.isfinite().all(-1) & trace.quat_w.isfinite().all(-1))
            return first_substep(bad), first_substep(outside)
        hit, first, _ = collides_along(self.world.scene, trace.pos_w, trace.quat_w, trace.prev_pos_w,
                                       trace.prev_quat_w, segments=self.cfg.episode.collision_samples)
        return torch.where(hit, first, num_sub), first_substep(outside)

    def _reward_inputs(self, pos_w: Tensor, quat_w: Tensor, vel_w: Tensor, target: Tensor, passed: Tensor,
                       act: Tensor, terms: Terminations) -> RewardInputs:
        wps = self.world.waypoints
        idx = target.clamp(max=wps.num_waypoints - 1)
        tgt_pos = obs.gather_waypoint(wps.pos_w, idx)
        tgt_quat = obs.gather_waypoint(wps.quat_w, idx)
        cam_pos, cam_quat = camera_pose_w(pos_w, quat_w, self.mount_pos_b, self.mount_tilt)
        # distance before this step to the same target; re-based when a waypoint was passed (progress is 0 then)
        return RewardInputs(
            target_dist=(tgt_pos - pos_w).norm(dim=-1), prev_target_dist=self.target_dist, passed=passed,
            cam_pos_w=cam_pos, cam_axis_w=obs.x_axis_w(cam_quat), target_pos_w=tgt_pos,
            target_pos_g=quat_rotate_inv(tgt_quat, pos_w - tgt_pos),
            target_width=obs.gather_waypoint(wps.width, idx), target_height=obs.gather_waypoint(wps.height, idx),
            action=act, prev_action=self.last_action, vel_b=quat_rotate_inv(quat_w, vel_w),
            crashed=terms.crashed, timed_out=terms.timeout, clearance=self._clearance(pos_w, quat_w),
        )

    def _clearance(self, pos_w: Tensor, quat_w: Tensor) -> Tensor:
        """(N,) m exact box clearance for the proximity term; +inf (not computed) while its weight is 0."""
        if self.cfg.rewards.weights.proximity == 0.0 or not self._solid:
            return torch.full((self.num_envs,), float("inf"), device=self.device)
        return drone_clearance(self.world.scene, pos_w, quat_w, ground=True).nan_to_num(float("inf"))

    def _episode_log(self, ended: Tensor, terms: Terminations) -> dict[str, Tensor]:
        """Per-episode reward sums and termination reasons of the envs that ended, each (K,)."""
        if not ended.numel():
            return {}
        log = {f"Episode_Reward/{name}": total[ended].clone() for name, total in self.episode_sums.items()}
        log.update({f"Episode_Termination/{name}": flag[ended].float() for name, flag in terms.as_dict().items()})
        log["Episode/length_steps"] = self.episode_length_buf[ended].float()
        return log

    def _draw_worlds(self, ids: Tensor) -> None:
        """New worlds, camera mounts and (if enabled) dynamics for ``ids`` (K,) long; no re-spawn."""
        k = ids.shape[0]
        fresh = new_worlds(self.cfg, k, self.generator, self.device)
        self.world.assign(ids, fresh)
        self._corners_w[ids] = fresh.waypoints.corners_w()
        self._solid = _has_solids(self.world)
        if self.camera is not None:
            self.camera.scene_changed(ids)
        pos_b, tilt = sample_mounts(self.cfg.camera, k, self.generator, self.device)
        self.mount_pos_b[ids], self.mount_tilt[ids] = pos_b, tilt
        if self.cfg.randomize_dynamics:
            self.quad.randomize_params(ids)

    def _reset_envs(self, ids: Tensor) -> None:
        if not ids.numel():
            return
        wps = self.world.waypoints
        p0, q0, p1 = wps.pos_w[ids, 0], wps.quat_w[ids, 0], wps.pos_w[ids, 1]
        scene = self.world.scene.select(ids)
        lo, hi = self.world.bounds_lo_w[ids], self.world.bounds_hi_w[ids]

        def unsafe(pos: Tensor, quat: Tensor) -> Tensor:
            if not self._solid:
                return out_of_bounds(pos, lo, hi)
            hit, _, _ = collides_along(scene, pos.unsqueeze(1), quat.unsqueeze(1), pos, quat)
            return hit | out_of_bounds(pos, lo, hi)

        init, fallback = safe_init(p0, q0, p1, self.cfg.init, self.generator, unsafe)
        self.spawn_fallbacks[ids] += fallback.long()
        self.quad.reset(ids, init.pos_w, init.quat_w, init.vel_w, init.ang_vel_b, check=False)
        self.spawn_pos_w[ids] = init.pos_w
        self.target[ids] = 1
        self.target_dist[ids] = (p1 - init.pos_w).norm(dim=-1)
        self.last_action[ids] = init.action
        self.episode_length_buf[ids] = 0
        for total in self.episode_sums.values():
            total[ids] = 0.0

    def _observe(self, ids: Tensor | None = None) -> TensorDict:
        """The observation groups of all envs, or of ``ids`` ((K,) long) only: batch [N] or [K].

        A subset's depth is rendered by a one-off camera on its sub-scene, so the env's camera keeps
        its packed primitives.
        """
        s, wps, o = self.quad.state, self.world.waypoints, self.cfg.obs
        sel = slice(None) if ids is None else ids
        pos_w, quat_w, last_action = s.pos_w[sel], s.quat_w[sel], self.last_action[sel]
        scene = self.world.scene if ids is None else self.world.scene.select(ids)
        with self._timed("observation"):
            state = obs.drone_state(pos_w, self.spawn_pos_w[sel], quat_w, s.vel_w[sel], s.ang_vel_b[sel], o)
            waypoints = obs.observed_waypoints(pos_w, quat_w, wps.pos_w[sel], wps.quat_w[sel], self._corners_w[sel],
                                               self.target[sel], o)
            policy = torch.cat((state, waypoints, last_action), dim=-1)  # 18 + 34 + 4 = 56
            groups = {"policy": policy, "state": state, "waypoints": waypoints, "last_action": last_action.clone()}
            if o.critic:
                clear = drone_clearance(scene, pos_w, quat_w, ground=True)
                groups["critic"] = torch.cat((policy, obs.clearance(clear, o)), dim=-1)
        if self.camera is not None:
            with self._timed("render"):
                cam_pos, cam_quat = camera_pose_w(pos_w, quat_w, self.mount_pos_b[sel], self.mount_tilt[sel])
                groups["depth"] = (self.camera.render(scene, cam_pos, cam_quat) if ids is None
                                   else render_depth(scene, cam_pos, cam_quat, self.camera.cfg))
        return TensorDict(groups, batch_size=[policy.shape[0]], device=self.device)

    @contextmanager
    def _timed(self, section: str):
        if not self.profile:
            yield
            return
        if self.device.type == "cuda":
            torch.cuda.synchronize(self.device)
        t0 = time.perf_counter()
        yield
        if self.device.type == "cuda":
            torch.cuda.synchronize(self.device)
        self.timings[section] += time.perf_counter() - t0

    def _check_actions(self, actions: Tensor) -> None:
        if not isinstance(actions, Tensor):
            raise DroneraceError(f"RacingEnv.step: actions must be a torch tensor, got {type(actions).__name__}")
        if tuple(actions.shape) != (self.num_envs, obs.ACTION_DIM):
            raise DroneraceError(f"RacingEnv.step: actions must have shape ({self.num_envs}, 4), "
                                 f"got {tuple(actions.shape)}")
        if not actions.dtype.is_floating_point:
            raise DroneraceError(f"RacingEnv.step: actions must be a float tensor, got {actions.dtype}")
        if actions.device.type != self.device.type:
            raise DroneraceError(f"RacingEnv.step: actions are on {actions.device}, the env on {self.device}")

    def _check_ids(self, env_ids: Tensor | None) -> Tensor:
        if env_ids is None:
            return self._all
        if not isinstance(env_ids, Tensor) or env_ids.dim() != 1 or env_ids.dtype.is_floating_point \
                or env_ids.dtype == torch.bool:
            raise DroneraceError("RacingEnv: env_ids must be a 1-D integer tensor of env indices")
        ids = env_ids.to(self.device, torch.long)
        if ids.numel() and bool(((ids < 0) | (ids >= self.num_envs)).any()):
            raise DroneraceError(f"RacingEnv: env_ids must lie in [0, {self.num_envs - 1}]")
        if ids.unique().numel() != ids.numel():
            raise DroneraceError("RacingEnv: env_ids must not repeat")
        return ids


def _has_solids(world: World) -> bool:
    """Whether any env has an active primitive or a ground (one host sync, per randomize)."""
    scene = world.scene
    return bool(scene.active.any() | torch.isfinite(scene.ground_z).any())
