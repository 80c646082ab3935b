"""Analytic policy gradients: the policy learns from the gradient of a loss through the flown trajectory.

:class:`AnalyticRunner` replaces PPO's iteration of :class:`~dronerace.learn.runner.RandomizingRunner`
and keeps everything else (the actor and its checkpoint format, new tracks before every rollout,
the density curriculum, torchrun), so its checkpoints evaluate, export, warm-start and resume
like PPO's. One iteration of ``ppo.num_steps_per_env`` policy steps, after ``randomize()``:

1. the policy's mean action ``a_t = pi(o_t)`` flies the real env (rate controller, rotor lag,
   collisions, gates, resets); the depth features of ``o_t`` are the env's, never differentiated;
2. beside it, a differentiable state ``x_t`` (position, attitude, velocity, body rates, thrust)
   carries the gradient: its value is the real state, its gradient the surrogate's,
   ``x_{t+1} = real_{t+1} + s(x_t, a_t) - sg(s(x_t, a_t))`` (:mod:`dronerace.sim.surrogate`; sg = stop
   gradient), and the policy's state, waypoint and last-action inputs are computed from ``x_t``;
3. the loss of each step (:mod:`dronerace.learn.analytic_loss`) is summed over a window of
   ``analytic.horizon`` steps, averaged over envs and steps, and backpropagated once; one Adam
   step follows (gradient-norm clip ``ppo.max_grad_norm``); the state is detached between windows,
   and inside one the gradient through the state shrinks by ``analytic.gradient_decay`` per step;
4. an env whose episode ends restarts from its real reset state, detached.

With ``analytic.critic`` a learned value closes each window instead (:mod:`dronerace.learn.analytic_critic`):
the window's loss is the discounted sum of its step losses (plus ``crash_cost`` on crash steps) and
the discounted value of its last state, and the critic is fitted on the window after the policy's
step; its weights and Adam state are part of the checkpoint.

Logged per iteration: ``Loss/<term>`` (weighted, mean per env step), ``Loss/total`` (the loss
optimized, mean over windows), ``Loss/grad_norm`` (before the clip, mean over windows),
``Loss/learning_rate`` and the rollout's first-episode success (``Train/first_episode_finish``, as
PPO's; the curriculum follows it); with the critic also ``Loss/crash`` (the crash cost per env
step), ``Loss/critic`` (the fit's mean squared error) and ``Loss/value`` (the critic's mean value
of the window's states before its fit).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import torch
from rsl_rl.utils import reduce_gradients_in_buckets
from tensordict import TensorDict
from torch import Tensor, nn

from dronerace.env import observations as obs
from dronerace.env.step_info import StepInfo
from dronerace.errors import DroneraceError
from dronerace.learn import analytic_loss as terms
from dronerace.learn.analytic_critic import STATE_KEYS, WindowCritic, window_cost
from dronerace.learn.config import Backward, TrainCfg
from dronerace.learn.encoded_env import EncodedEnv
from dronerace.learn.runner import IterationStats, RandomizingRunner, sync_device
from dronerace.sim.config import SimCfg
from dronerace.sim.pipeline import make_step_fn
from dronerace.sim.state import QuadParams, QuadState
from dronerace.sim.surrogate import SurrogateConsts, collective_thrust, surrogate_step


@dataclass
class DiffState:
    """The drone state the gradient flows through (N envs); values equal the real simulator's.

    ``quad``: the backward model's state fields (:attr:`BackwardModel.fields`), the first four
    always pos_w (N, 3) m world, quat_w (N, 4) (w, x, y, z) body -> world, vel_w (N, 3) m/s world,
    ang_vel_b (N, 3) rad/s body (FLU). ``last_action``: (N, 4) AETR, the command of the previous
    step (a policy input).
    """

    quad: tuple[Tensor, ...]
    last_action: Tensor

    def map(self, fn) -> DiffState:
        """A state of ``fn`` applied to every tensor."""
        return DiffState(tuple(fn(f) for f in self.quad), fn(self.last_action))


class SimulatorBackward:
    """The gradient through the real step itself (rate controller, clamps, airmode, rotor lag):
    the eager torch pipeline re-run on the differentiable state. Fields: the nine float fields
    of :class:`~dronerace.sim.state.QuadState`, in its order."""

    def __init__(self, cfg: SimCfg, device: torch.device) -> None:
        self.fn = make_step_fn(cfg, device)

    @staticmethod
    def fields(state: QuadState, params: QuadParams) -> tuple[Tensor, ...]:
        return state.as_tuple()[:9]

    def step(self, quad: tuple[Tensor, ...], action: Tensor, params: QuadParams) -> tuple[Tensor, ...]:
        count = torch.zeros(action.shape[0], dtype=torch.int64, device=action.device)
        return self.fn(action, *quad, count, *params.as_tuple())[:9]


class SurrogateBackward:
    """The gradient through :mod:`dronerace.sim.surrogate`. Fields: pos_w, quat_w, vel_w,
    ang_vel_b and the collective thrust (N,) N."""

    def __init__(self, cfg: SimCfg, device: torch.device) -> None:
        self.k = SurrogateConsts.create(cfg)

    def fields(self, state: QuadState, params: QuadParams) -> tuple[Tensor, ...]:
        return (state.pos_w, state.quat_w, state.vel_w, state.ang_vel_b,
                collective_thrust(state.rotor_rpm, params.thrust_scale, self.k))

    def step(self, quad: tuple[Tensor, ...], action: Tensor, params: QuadParams) -> tuple[Tensor, ...]:
        return surrogate_step(*quad, action, params.mass, params.thrust_scale, self.k)


BACKWARD = {Backward.SIMULATOR: SimulatorBackward, Backward.SURROGATE: SurrogateBackward}


@dataclass
class Window:
    """What one window of H steps flew (N envs); the fields after ``terms`` only with the critic."""

    terms: Tensor
    """(len(TERMS),) each loss term's mean over envs and steps (differentiable)."""
    costs: Tensor | None = None
    """(H, N) loss units, each step's loss per env: its terms' sum plus the crash cost (differentiable)."""
    ends: Tensor | None = None
    """(H, N) bool, the episode ended in that step."""
    observations: TensorDict | None = None
    """[H + 1, N] the env's observations of the states s_0 .. s_H (detached)."""
    crash: Tensor | None = None
    """() loss units, the crash cost's mean over envs and steps."""


CRITIC_LOGS = ("crash", "critic", "value")
"""The critic's log keys (``Loss/<key>``), after the terms, total and grad norm."""


def straight_through(real: Tensor, model: Tensor) -> Tensor:
    """``real`` in value, the gradient of ``model``: ``real + model - sg(model)`` (exactly ``real``)."""
    return real + (model - model.detach())


def decay_gradient(x: Tensor, factor: float) -> Tensor:
    """``x`` in value (exactly), its gradient times ``factor``."""
    return x + (factor - 1.0) * (x - x.detach())


def racing_env(env: EncodedEnv):
    """The :class:`~dronerace.env.racing_env.RacingEnv` inside the runner's env wrappers."""
    inner = env
    while not hasattr(inner, "quad"):
        inner = getattr(inner, "env", None)
        if inner is None:
            raise DroneraceError("analytic.enabled: needs the racing env (its simulator and exact geometry)")
    return inner


class AnalyticRunner(RandomizingRunner):
    """RandomizingRunner whose iteration learns from analytic gradients instead of a PPO update."""

    def __init__(self, env: EncodedEnv, cfg: TrainCfg, generator: torch.Generator, device: str) -> None:
        super().__init__(env, cfg, generator, device)
        self.analytic = cfg.analytic
        self.racing = racing_env(env)
        if self.racing.device != torch.device(device):
            raise DroneraceError("analytic.enabled: the env and the policy must be on one device")
        self.model = BACKWARD[cfg.analytic.backward](self.racing.cfg.sim, self.racing.device)
        self.radius = self.racing.cfg.drone_box.radius
        self.step_dt = self.racing.cfg.sim.dt * self.racing.cfg.sim.substeps
        self.max_grad_norm = cfg.ppo.max_grad_norm
        self.alg.set_learning_rate(cfg.analytic.learning_rate)
        self.critic: WindowCritic | None = None
        if cfg.analytic.critic:  # drawn after the actor, from the policy's generator: a warm start leaves it fresh
            self.critic = WindowCritic(env.get_observations().to(self.device), self.alg.actor.obs_groups,
                                       cfg.analytic, cfg.policy, generator, self.gpu_world_size,
                                       self.alg.grad_reduce_bucket_mb)
            if self.is_distributed:
                self.critic.broadcast()

    # ------------------------------------------------------------------ iteration

    def iterate(self) -> IterationStats:
        """One iteration: (randomize), ``num_steps_per_env / horizon`` windows of rollout + backward + Adam."""
        self.alg.train_mode()
        t0 = time.perf_counter()
        env_time = 0.0
        with torch.no_grad():
            if self.renew_worlds():
                self._episodes.restart(self.world_kinds())
        env_obs = self.env.get_observations().to(self.device)
        x = self._real_state()
        keys = (*terms.TERMS, "total", "grad_norm", *(CRITIC_LOGS if self.critic is not None else ()))
        sums = torch.zeros(len(keys), device=self.device)
        steps, windows = self.cfg["num_steps_per_env"], self.cfg["num_steps_per_env"] // self.analytic.horizon
        for _ in range(windows):
            x, env_obs, window, dt = self._fly_window(x.map(Tensor.detach), env_obs)
            env_time += dt
            loss = window.terms.sum() if self.critic is None else self._critic_loss(window, x, env_obs)
            grad_norm = self._optimize(loss)
            logged = [window.terms.detach(), loss.detach().view(1), grad_norm.view(1)]
            if self.critic is not None:
                fit = self.critic.fit(window.observations, window.costs.detach(), window.ends)
                logged += [window.crash.view(1), fit]
            sums += torch.cat(logged)
        with torch.no_grad():  # the log reads the (state-independent, unchanged) action std from the distribution
            self.alg.actor.update_distribution(self._policy_obs(x.map(Tensor.detach), env_obs))
        sync_device(self.device)
        total = time.perf_counter() - t0
        means = (sums / windows).tolist()  # one host sync per iteration
        losses = dict(zip(keys, means)) | {"learning_rate": self.alg.learning_rate}
        self.current_learning_iteration += 1
        return IterationStats(env_time, total - env_time, self.gpu_world_size * self.env.num_envs * steps, losses,
                              self._episodes.summary())

    def _fly_window(self, x: DiffState, env_obs: TensorDict) -> tuple[DiffState, TensorDict, Window, float]:
        """Fly ``analytic.horizon`` steps from ``x``; the state and observation after them, what the window
        flew and the env's wall time (s)."""
        means = torch.zeros(len(terms.TERMS), device=self.device)
        env_time = 0.0
        costs, ends, crashes, seen = [], [], [], [env_obs]
        for _ in range(self.analytic.horizon):
            x, env_obs, step_terms, info, dt = self._step(x, self.alg.actor(self._policy_obs(x, env_obs)))
            env_time += dt
            means = means + torch.stack([t.mean() for t in step_terms.values()])
            if self.critic is not None:
                crashes.append(self.analytic.crash_cost * info.crashed.to(means.dtype))
                costs.append(torch.stack(list(step_terms.values())).sum(0) + crashes[-1])
                ends.append(info.done)
                seen.append(env_obs)
        window = Window(means / self.analytic.horizon)
        if self.critic is not None:
            window.costs, window.ends, window.crash = torch.stack(costs), torch.stack(ends), torch.stack(crashes).mean()
            window.observations = torch.stack([o.select(*self.alg.actor.obs_groups) for o in seen])
        return x, env_obs, window, env_time

    def _critic_loss(self, window: Window, x: DiffState, env_obs: TensorDict) -> Tensor:
        """The window's loss with the critic (0-d): its discounted cost closed by the value of the state
        ``x`` it ended in (:func:`~dronerace.learn.analytic_critic.window_cost`), the mean over envs,
        divided by the horizon as the plain loss is."""
        tail = self.critic.tail_value(self._policy_obs(x, env_obs))
        return window_cost(window.costs, window.ends, tail, self.analytic.gamma).mean() / self.analytic.horizon

    def _step(self, x: DiffState, action: Tensor) -> tuple[DiffState, TensorDict, dict[str, Tensor], StepInfo, float]:
        """Fly ``action`` (N, 4) in the real env; the next differentiable state, the env's next
        observation, this step's weighted loss terms (each (N,)), the env's step info and its wall
        time (s)."""
        env = self.racing
        wps, world = env.world.waypoints, env.world
        target = env.state.target.clamp(max=wps.num_waypoints - 1)
        gate = terms.Gate(*(obs.gather_waypoint(v, target) for v in (wps.pos_w, wps.quat_w, wps.width, wps.height)))
        t0 = time.perf_counter()
        with torch.no_grad():
            env_obs, rewards, dones, extras = self.env.step(action.detach())
        dt = time.perf_counter() - t0
        env_obs = env_obs.to(self.device)
        info = extras["step"]
        self._episodes.add(rewards.to(self.device), dones.to(self.device), extras)
        params = env.quad.params
        model = self.model.step(x.quad, action, params)
        trace = info.trace  # the pose before an ended env's reset; the rest is unused for those
        real = (trace.pos_w[:, -1], trace.quat_w[:, -1], trace.vel_w[:, -1], trace.ang_vel_b[:, -1],
                *self.model.fields(env.quad.state, params)[4:])
        quad = tuple(straight_through(r, m) for r, m in zip(real, model))
        pos, vel = quad[0], quad[2]
        applied = action.clamp(-1.0, 1.0)  # what the env flew and reports as the last action
        w, a = self.analytic.weights, self.analytic
        aim = terms.aim_point(pos, gate, a.gate_margin, a.gate_lead)
        step_terms = {
            "progress": w.progress * terms.progress_term(pos, vel, aim, self.step_dt, ~info.done),
            "obstacle": w.obstacle * terms.obstacle_term(world.scene, pos, self.radius, a.safe),
            "ground": w.ground * terms.ground_term(pos, world.scene.ground_z, self.radius, a.safe),
            "bounds": w.bounds * terms.bounds_term(pos, world.bounds_lo_w, world.bounds_hi_w, self.radius, a.safe),
            "smooth": w.smooth * terms.smooth_term(applied, x.last_action),
            "action_bound": w.action_bound * terms.action_bound_term(action),
        }
        flown = DiffState(quad, applied).map(lambda f: decay_gradient(f, a.gradient_decay))
        restart = self._real_state()
        ended = info.done

        def pick(f: Tensor, r: Tensor) -> Tensor:
            return torch.where(ended.view(-1, *([1] * (f.dim() - 1))), r, f)

        return DiffState(tuple(map(pick, flown.quad, restart.quad)), pick(flown.last_action, restart.last_action)), \
            env_obs, step_terms, info, dt

    def _optimize(self, loss: Tensor) -> Tensor:
        """Backward, (all-reduce), clip, Adam step; returns the gradient norm before the clip (0-d)."""
        params = self.alg.params
        self.alg.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.is_distributed:
            reduce_gradients_in_buckets(params, self.gpu_world_size, self.alg.grad_reduce_bucket_mb)
        grad_norm = nn.utils.clip_grad_norm_(params, self.max_grad_norm)
        self.alg.optimizer.step()
        return grad_norm.detach()

    # ------------------------------------------------------------------ checkpoint

    def training_state(self) -> dict:
        """PPO's training state (the actor and its Adam), and with the critic its weights and Adam."""
        state = super().training_state()
        return state if self.critic is None else state | self.critic.state_dict()

    def load_training_state(self, state: dict) -> None:
        """Inverse of :meth:`training_state`.

        Raises:
            DroneraceError: the critic is on and the checkpoint holds none.
        """
        super().load_training_state(state)
        if self.critic is None:
            return
        if not all(key in state for key in STATE_KEYS):
            raise DroneraceError("analytic.critic: the checkpoint holds no critic (its run had analytic.critic "
                                 "off) and cannot resume with one; start a new run from it with "
                                 "policy.warm_start=CHECKPOINT")
        self.critic.load_state_dict(state)

    # ------------------------------------------------------------------ state and observations

    def _real_state(self) -> DiffState:
        """The env's current drone state and last action, detached."""
        quad = self.racing.quad
        return DiffState(tuple(f.clone() for f in self.model.fields(quad.state, quad.params)),
                         self.racing.state.last_action.clone())

    def _policy_obs(self, x: DiffState, env_obs: TensorDict) -> TensorDict:
        """The actor's input groups computed from ``x`` (differentiable; the depth features from the env).

        Equal in value to the env's own observation: the same pure functions of the same state.
        """
        env = self.racing
        o, st, wps = env.cfg.obs, env.state, env.world.waypoints
        pos_w, quat_w, vel_w, ang_vel_b = x.quad[:4]
        groups = {
            "state": obs.drone_state(pos_w, st.spawn_pos_w, quat_w, vel_w, ang_vel_b, o),
            "waypoints": obs.observed_waypoints(pos_w, quat_w, wps.pos_w, wps.quat_w, env.gate_corners_w(),
                                                st.target, o),
            "last_action": x.last_action,
        }
        for name in self.alg.actor.obs_groups:
            if name not in groups:
                groups[name] = env_obs[name]
        return TensorDict(groups, batch_size=[env.num_envs], device=self.device)
