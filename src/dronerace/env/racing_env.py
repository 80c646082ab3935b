"""``RacingEnv``: the batched racing POMDP (paper §III-B), the thin owner that calls the pure terms in order.

One env step holds the AETR action for ``cfg.sim.substeps`` physics substeps (10 x 4 ms = 25 Hz).
Per step: physics -> exact collision and out-of-bounds at every substep -> waypoint passing on every
substep segment -> terminations -> rewards (at the crash substep's pose on a crash step) -> reset of
ended envs (same track) -> observations. The per-env mutable state is one :class:`EnvState`; what a
step knows is one :class:`StepInfo` in ``extras["step"]``.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import fields, replace

import torch
from tensordict import TensorDict
from torch import Tensor

from dronerace.env import observations as obs
from dronerace.env.config import EnvCfg
from dronerace.env.gates import advance_targets, path_segments, segment_crossings
from dronerace.env.randomize import new_worlds
from dronerace.env.resets import safe_init
from dronerace.env.rewards import RewardInputs, weighted_terms
from dronerace.env.state import EnvState
from dronerace.env.step_info import StepInfo
from dronerace.env.terminations import ENDINGS, Termination, first_substep, is_crash, resolve, valid_segments
from dronerace.errors import DroneraceError
from dronerace.sensors.camera import DepthCamera, render_depth
from dronerace.sensors.pinhole import camera_pose_w, sample_mounts
from dronerace.sim.device import resolve_device
from dronerace.sim.frames import quat_rotate_inv
from dronerace.sim.quadrotor import Quadrotor
from dronerace.sim.state import QuadState, StepTrace
from dronerace.world.collision import NO_HIT, collides_along, out_of_bounds
from dronerace.world.world import World

TIMED_SECTIONS = ("physics", "collision", "waypoints", "reward", "reset", "render", "observation")
"""Names of the step sections measured when ``RacingEnv.profile`` is on."""


class RacingEnv:
    """N racing drones, each on its own track, stepped together on one device.

    Attributes read by the adapters: ``num_envs``, ``num_actions`` (4), ``max_episode_length``,
    ``episode_length_buf`` (N,) long, ``device``, ``cfg``. The env's parts: ``quad`` (the drones and
    their ``QuadState``), ``world`` (tracks and scenes), ``state`` (:class:`EnvState`: target,
    spawn, last action, episode sums, camera mounts, ...).

    Two switches serve the Gymnasium and Stable-Baselines3 adapters (both off for rsl_rl training):
    ``world_per_episode`` gives an env whose episode ends inside :meth:`step` a new world, camera
    mount and (if enabled) dynamics, as :meth:`randomize` does, instead of a re-spawn on its current
    track (a Gymnasium ``reset`` is a new track); ``keep_final_obs`` puts the ended envs' last
    observations, taken before their reset, in :attr:`StepInfo.final_obs`.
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
        self.state = EnvState.zeros(num_envs, *sample_mounts(cfg.camera, num_envs, self.generator, self.device))
        self.profile = False
        self.timings = dict.fromkeys(TIMED_SECTIONS, 0.0)
        """s, accumulated per section while ``profile`` is True."""
        self._all = torch.arange(num_envs, device=self.device)
        self._corners_w = self.world.waypoints.corners_w()
        self._corners_version = self.world.waypoints.edits.version
        self._solid = _has_solids(self.world)
        self._safe_action = torch.tensor(cfg.sim.safe_action, device=self.device)
        self._reset_envs(self._all)
        self._obs = self._observe()

    # ------------------------------------------------------------------ public API

    @property
    def episode_length_buf(self) -> Tensor:
        """(N,) long: steps taken in the current episode (``state.episode_length_buf``, the buffer itself)."""
        return self.state.episode_length_buf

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
            ``time_outs`` (N,) bool, ``log`` (Episode_Reward/<term> and Episode_Termination/<reason>
            of the episodes that ended this step) and ``step`` (the :class:`StepInfo`).
        """
        self._check_actions(actions)
        finite = actions.isfinite().all(dim=-1)
        act = torch.where(finite.unsqueeze(-1), actions, self._safe_action).clamp(-1.0, 1.0).float()
        wps = self.world.waypoints
        with self._timed("physics"):
            trace = self.quad.step(act)
        st = self.state
        with self._timed("collision"):
            hit_substep, hit_prim, oob_substep = self._crash_substeps(trace)
        num_sub = trace.pos_w.shape[1]
        crash_substep = torch.minimum(hit_substep, oob_substep)
        with self._timed("waypoints"):
            crossed = segment_crossings(*path_segments(trace.prev_pos_w, trace.pos_w), wps.pos_w, wps.quat_w,
                                        wps.width, wps.height)
            target, passed = advance_targets(crossed, st.target, valid_segments(crash_substep, num_sub),
                                             self.num_tracked)
        st.episode_length_buf += 1
        code = resolve(hit_substep, oob_substep, ~finite, target >= self.num_tracked,
                       st.episode_length_buf, self.max_episode_length, num_sub)
        collided = code == Termination.COLLISION
        info = StepInfo(trace=trace, termination=code,
                        end_substep=torch.where(is_crash(code), crash_substep, num_sub - 1),
                        contact_prim=torch.where(collided, hit_prim, NO_HIT), passed=passed)
        with self._timed("reward"):
            inputs = self._reward_inputs(info, target, act)
            weighted = weighted_terms(inputs, self.cfg.rewards)
            reward = torch.stack(list(weighted.values())).sum(0)
            for name, value in weighted.items():
                st.episode_sums[name] += value
        st.target, st.target_dist, st.last_action = target, inputs.target_dist, act
        ended = info.done.nonzero().squeeze(-1)  # the one host sync per step
        info.final_obs = self._observe(ended) if self.keep_final_obs and ended.numel() else None
        with self._timed("reset"):
            log = self._episode_log(ended, code)
            if ended.numel():
                if self.world_per_episode:
                    self._draw_worlds(ended)
                self._reset_envs(ended)
        self._obs = self._observe()
        return self._obs, reward, info.done, {"time_outs": info.timed_out, "log": log, "step": info}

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

    @torch.no_grad()
    def keep(self, env_ids: Tensor) -> None:
        """Drop every env but ``env_ids`` ((K,) long, in the order given): the env goes on as K envs.

        The kept envs' drones, worlds, episode state and current observations are carried over
        unchanged (each tensor keeps its memory layout), the generator is shared, so their later
        steps are the ones they would have flown in the larger batch; the evaluation drops the envs
        that have flown their quota this way.
        """
        ids = self._check_ids(env_ids)
        if not ids.numel():
            raise DroneraceError("RacingEnv.keep: keep at least one env")
        k = ids.numel()
        quad = Quadrotor(self.cfg.sim, k, self.device, self.generator)
        quad.state = QuadState(*(_take_rows(x, ids) for x in self.quad.state.as_tuple()))
        for dst, src in zip(quad.params.as_tuple(), self.quad.params.as_tuple()):
            dst.copy_(src[ids])  # in place: a Warp step reads the buffers it adopted
        st = self.state
        self.state = EnvState(**{f.name: {n: _take_rows(v, ids) for n, v in st.episode_sums.items()}
                                 if f.name == "episode_sums" else _take_rows(getattr(st, f.name), ids)
                                 for f in fields(EnvState)})
        self.quad, self.num_envs, self._all = quad, k, torch.arange(k, device=self.device)
        self.world = self.world.select(ids)  # a new scene object: the camera re-packs it on its next render
        self._corners_w = self._corners_w[ids]
        self._corners_version = self.world.waypoints.edits.version
        self._obs = self._obs[ids]  # the solid flag stays: a subset has no more solids than the whole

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

    def _crash_substeps(self, trace: StepTrace) -> tuple[Tensor, Tensor, Tensor]:
        """First substep in contact (S = none), its primitive (``GROUND``; ``NO_HIT`` for none or a
        non-finite pose) and the first substep out of bounds (S = none), each (N,) long."""
        n, num_sub = trace.pos_w.shape[:2]
        outside = out_of_bounds(trace.pos_w.reshape(-1, 3), self.world.bounds_lo_w.repeat_interleave(num_sub, 0),
                                self.world.bounds_hi_w.repeat_interleave(num_sub, 0)).view(n, num_sub)
        if not self._solid:  # nothing to touch in any env (e.g. the obstacle-free state task)
            # a non-finite pose still ends the episode, as collides_along would report it
            bad = ~(trace.pos_w.isfinite().all(-1) & trace.quat_w.isfinite().all(-1))
            return first_substep(bad), torch.full((n,), NO_HIT, device=self.device), first_substep(outside)
        hit, first, prim = collides_along(self.world.scene, trace.pos_w, trace.quat_w, trace.prev_pos_w,
                                          trace.prev_quat_w, box=self.cfg.drone_box,
                                          segments=self.cfg.episode.collision_samples)
        return torch.where(hit, first, num_sub), prim, first_substep(outside)

    def _reward_inputs(self, info: StepInfo, target: Tensor, act: Tensor) -> RewardInputs:
        """The reward inputs at the pose after substep ``info.end_substep``: the last substep, or the
        crash substep on a crash step (the drone does not fly on through the obstacle).

        Args:
            target: (N,) long, the target waypoint after this step.
            act: (N, 4) AETR, the applied action.
        """
        end = info.end_substep.view(-1, 1, 1)
        pos_w, quat_w, vel_w = (x.gather(1, end.expand(-1, 1, x.shape[-1])).squeeze(1)
                                for x in (info.trace.pos_w, info.trace.quat_w, info.trace.vel_w))
        wps, st = self.world.waypoints, self.state
        idx = target.clamp(max=wps.num_waypoints - 1)
        tgt_pos = obs.gather_waypoint(wps.pos_w, idx)
        tgt_quat = obs.gather_waypoint(wps.quat_w, idx)
        cam_pos, cam_quat = camera_pose_w(pos_w, quat_w, st.mount_pos_b, st.mount_tilt)
        # distance before this step to the same target; re-based when a waypoint was passed (progress is 0 then)
        return RewardInputs(
            target_dist=(tgt_pos - pos_w).norm(dim=-1), prev_target_dist=st.target_dist, passed=info.passed,
            cam_pos_w=cam_pos, cam_axis_w=obs.x_axis_w(cam_quat), target_pos_w=tgt_pos,
            target_pos_g=quat_rotate_inv(tgt_quat, pos_w - tgt_pos),
            target_width=obs.gather_waypoint(wps.width, idx), target_height=obs.gather_waypoint(wps.height, idx),
            action=act, prev_action=st.last_action, vel_b=quat_rotate_inv(quat_w, vel_w),
            crashed=info.crashed, timed_out=info.timed_out,
        )

    def _episode_log(self, ended: Tensor, code: Tensor) -> dict[str, Tensor]:
        """Per-episode reward sums and termination reasons of the envs that ended, each (K,).

        ``code``: (N,) long :class:`Termination` of the step."""
        if not ended.numel():
            return {}
        st = self.state
        log = {f"Episode_Reward/{name}": total[ended].clone() for name, total in st.episode_sums.items()}
        log.update({f"Episode_Termination/{t.name.lower()}": (code[ended] == t).float() for t in ENDINGS})
        log["Episode/length_steps"] = st.episode_length_buf[ended].float()
        return log

    def gate_corners_w(self) -> Tensor:
        """(N, G, 4, 3) m, world frame: every waypoint's corners, refreshed for the envs the
        waypoints' edit log names since the last call (no device sync while nothing changed)."""
        wps = self.world.waypoints
        if wps.edits.version != self._corners_version:
            ids = wps.edits.changed_since(self._corners_version)
            if ids is None:
                self._corners_w = wps.corners_w()
            else:
                ids = ids.to(self.device)
                self._corners_w[ids] = wps.select(ids).corners_w()
            self._corners_version = wps.edits.version
        return self._corners_w

    def _draw_worlds(self, ids: Tensor) -> None:
        """New worlds, camera mounts and (if enabled) dynamics for ``ids`` (K,) long; no re-spawn."""
        k = ids.shape[0]
        fresh = new_worlds(self.cfg, k, self.generator, self.device)
        self.world.assign(ids, fresh)
        # only the fresh worlds can add solids; a full redraw may also remove them all
        self._solid = _has_solids(self.world) if k == self.num_envs else self._solid or _has_solids(fresh)
        pos_b, tilt = sample_mounts(self.cfg.camera, k, self.generator, self.device)
        self.state.mount_pos_b[ids], self.state.mount_tilt[ids] = pos_b, tilt
        if self.cfg.randomize_dynamics:
            self.quad.randomize_params(ids)

    def _reset_envs(self, ids: Tensor) -> None:
        if not ids.numel():
            return
        wps = self.world.waypoints
        p0, q0, p1 = wps.pos_w[ids, 0], wps.quat_w[ids, 0], wps.pos_w[ids, 1]
        rows = ids.repeat(self.cfg.init.spawn_tries)  # safe_init's tries, try-major
        scene = self.world.scene.select(rows)
        lo, hi = self.world.bounds_lo_w[rows], self.world.bounds_hi_w[rows]

        def unsafe(pos: Tensor, quat: Tensor) -> Tensor:
            if not self._solid:
                return out_of_bounds(pos, lo, hi)
            hit, _, _ = collides_along(scene, pos.unsqueeze(1), quat.unsqueeze(1), pos, quat, box=self.cfg.drone_box)
            return hit | out_of_bounds(pos, lo, hi)

        init, fallback = safe_init(p0, q0, p1, self.cfg.init, self.generator, unsafe)
        self.state.spawn_fallbacks[ids] += fallback.long()
        self.quad.reset(ids, init.pos_w, init.quat_w, init.vel_w, init.ang_vel_b, check=False)
        self.state.begin_episode(ids, init.pos_w, (p1 - init.pos_w).norm(dim=-1), init.action)

    def _observe(self, ids: Tensor | None = None) -> TensorDict:
        """The observation groups of all envs, or of ``ids`` ((K,) long) only: batch [N] or [K].

        A subset's depth is rendered by a one-off camera on its sub-scene, so the env's camera keeps
        its packed primitives.
        """
        s, wps, o, st = self.quad.state, self.world.waypoints, self.cfg.obs, self.state
        sel = slice(None) if ids is None else ids
        pos_w, quat_w, last_action = s.pos_w[sel], s.quat_w[sel], st.last_action[sel]
        # the subset's sub-scene is gathered only for the depth image
        scene = self.world.scene if ids is None or self.camera is None else self.world.scene.select(ids)
        with self._timed("observation"):
            state = obs.drone_state(pos_w, st.spawn_pos_w[sel], quat_w, s.vel_w[sel], s.ang_vel_b[sel], o)
            waypoints = obs.observed_waypoints(pos_w, quat_w, wps.pos_w[sel], wps.quat_w[sel], self.gate_corners_w()[sel],
                                               st.target[sel], o)
            policy = torch.cat((state, waypoints, last_action), dim=-1)  # 18 + 34 + 4 = 56
            groups = {"policy": policy, "state": state, "waypoints": waypoints, "last_action": last_action.clone()}
        if self.camera is not None:
            with self._timed("render"):
                cam_pos, cam_quat = camera_pose_w(pos_w, quat_w, st.mount_pos_b[sel], st.mount_tilt[sel])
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


def _take_rows(x: Tensor, ids: Tensor) -> Tensor:
    """``x[ids]`` with the memory layout of ``x`` (its dims ordered by stride as in ``x``): a
    (N, C) column-major state field stays column-major, so its later steps round as before."""
    order = sorted(range(x.dim()), key=lambda d: -x.stride(d))
    taken = x.permute(order).index_select(order.index(0), ids)  # contiguous in x's stride order
    return taken.permute([order.index(d) for d in range(x.dim())])


def _has_solids(world: World) -> bool:
    """Whether any env has an active primitive or a ground (one host sync, per randomize)."""
    scene = world.scene
    return bool(scene.active.any() | torch.isfinite(scene.ground_z).any())
