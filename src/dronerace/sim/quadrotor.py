"""``Quadrotor``: the owner of a batch of simulated drones (state, parameters, step, reset)."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from dronerace.cfg import validate
from dronerace.errors import DroneraceError
from dronerace.sim.config import Backend, RotorInit, SimCfg
from dronerace.sim.device import resolve_device
from dronerace.sim.frames import FLU_TO_FRD
from dronerace.sim.pipeline import make_step_fn
from dronerace.sim.rotors import hover_rpm
from dronerace.sim.state import QuadParams, QuadState, StepTrace


class Quadrotor:
    """N quadrotors with Betaflight-style rate control, stepped together on one device.

    Actions are AETR in [-1, 1]: aileron -> roll rate, elevator -> pitch rate (+ = nose up),
    throttle, rudder -> yaw rate (+ = nose right). Each :meth:`step` holds the action for
    ``cfg.substeps`` physics substeps of ``cfg.dt``. ``cfg.backend`` picks the step's implementation:
    torch ops (:mod:`dronerace.sim.pipeline`) or one Warp kernel (:mod:`dronerace.sim.step_warp`).
    """

    def __init__(self, cfg: SimCfg, num_envs: int, device: str | torch.device = "cpu",
                 generator: torch.Generator | None = None) -> None:
        validate(cfg)
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise DroneraceError(f"Quadrotor: num_envs must be a positive integer, got {num_envs!r}")
        self.cfg = cfg
        self.num_envs = num_envs
        self.device = resolve_device(device)
        if generator is None:
            generator = torch.Generator(device=self.device).manual_seed(0)
        elif generator.device.type != self.device.type:
            raise DroneraceError(f"Quadrotor: generator is on {generator.device}, the simulation on {self.device}")
        self.generator = generator
        self.state = QuadState.create(num_envs, self.device)
        self.params = self._nominal_params()
        self._flip = torch.tensor(FLU_TO_FRD, device=self.device)
        r = cfg.randomization
        self._dr_ranges = torch.tensor((r.mass_scale, r.inertia_scale, r.thrust_scale, r.motor_tau_scale),
                                       device=self.device)  # (4, 2) lo, hi of each scale
        self._inertia = torch.tensor(cfg.body.inertia, device=self.device)
        if cfg.backend is Backend.WARP:
            from dronerace.sim.step_warp import WarpStep  # imports warp only when asked for

            warp_step = WarpStep(cfg, num_envs, self.device)
            self.params = warp_step.adopt_params(self.params)  # randomize_params writes into its buffer
            self._step_fn = warp_step
        else:
            fn = make_step_fn(cfg, self.device)
            self._step_fn = torch.compile(fn, dynamic=False) if cfg.compile else fn

    @property
    def bad_action_count(self) -> Tensor:
        """(N,) int64, env steps since each env's last reset whose action needed sanitizing."""
        return self.state.bad_action_count

    def step(self, actions: Tensor) -> StepTrace:
        """Advance all envs by one action (``cfg.substeps`` physics substeps).

        NaN/inf action elements are replaced by ``cfg.safe_action``, the rest clamped to [-1, 1];
        each env's step with such an element adds one to ``bad_action_count`` for that env only.

        Args:
            actions: (N, 4) AETR in [-1, 1].

        Returns:
            The substep trace of this step.
        """
        if not isinstance(actions, Tensor) or actions.shape != (self.num_envs, 4):
            shape = tuple(actions.shape) if isinstance(actions, Tensor) else type(actions).__name__
            raise DroneraceError(f"Quadrotor.step: actions must be a tensor of shape ({self.num_envs}, 4), got {shape}")
        if actions.device.type != self.device.type:
            raise DroneraceError(f"Quadrotor.step: actions are on {actions.device}, the simulation on {self.device}")
        out = self._step_fn(actions.to(torch.float32), *self.state.as_tuple(), *self.params.as_tuple())
        self.state = QuadState(*out[:10])
        return StepTrace(*out[10:])

    def reset(self, env_ids: Tensor, pos_w: Tensor, quat_w: Tensor, vel_w: Tensor, ang_vel_b: Tensor,
              rotor_rpm: Tensor | None = None, *, check: bool = True) -> None:
        """Set the state of the envs ``env_ids`` (K,) and clear their controller; others are untouched.

        Rotors start at ``rotor_rpm`` if given, else per ``cfg.rotor_init`` (0 RPM, as in the
        original, or the per-env hover speed). The previous measured rate of the D term is set to
        ``ang_vel_b`` so the first step has no derivative kick. ``bad_action_count`` restarts at 0.

        Args:
            env_ids: (K,) int64 env indices, no duplicates.
            pos_w: (K, 3) m, world frame.
            quat_w: (K, 4) (w, x, y, z), body -> world; normalized here.
            vel_w: (K, 3) m/s, world frame.
            ang_vel_b: (K, 3) rad/s, body frame (FLU).
            rotor_rpm: (K, 4) RPM, optional.
            check: validate indices and values (one host sync); False skips it.
        """
        k = self._check_reset(env_ids, pos_w, quat_w, vel_w, ang_vel_b, rotor_rpm, check)
        s = self.state
        dev = self.device
        if rotor_rpm is None:
            if self.cfg.rotor_init is RotorInit.HOVER:
                rotor_rpm = self._hover_rpm(env_ids).expand(k, 4)
            else:
                rotor_rpm = torch.zeros(k, 4, device=dev)
        rotor_rpm = rotor_rpm.to(dev, torch.float32)
        ang = ang_vel_b.to(dev, torch.float32)
        quat = quat_w.to(dev, torch.float32)
        s.pos_w[env_ids] = pos_w.to(dev, torch.float32)
        s.quat_w[env_ids] = quat / quat.norm(dim=-1, keepdim=True)
        s.vel_w[env_ids] = vel_w.to(dev, torch.float32)
        s.ang_vel_b[env_ids] = ang
        s.rotor_rpm[env_ids] = rotor_rpm
        s.rotor_rpm_target[env_ids] = rotor_rpm
        s.i_term[env_ids] = 0.0
        s.prev_rate[env_ids] = ang * self._flip
        s.d_filt[env_ids] = 0.0
        s.bad_action_count[env_ids] = 0

    def randomize_params(self, env_ids: Tensor | None = None) -> None:
        """Draw new mass, inertia, thrust and motor-lag scales for ``env_ids`` (K,) (all if None).

        Each scale ~ U(lo, hi) from ``cfg.randomization``, drawn with ``self.generator``.
        """
        if env_ids is None:
            env_ids = torch.arange(self.num_envs, device=self.device)
        u = torch.rand(env_ids.shape[0], 4, generator=self.generator, device=self.device)
        scale = self._dr_ranges[:, 0] + (self._dr_ranges[:, 1] - self._dr_ranges[:, 0]) * u
        b, rc, p = self.cfg.body, self.cfg.rotors, self.params
        p.mass[env_ids] = b.mass * scale[:, :1]  # mass: *U(mass_scale)
        p.inertia[env_ids] = self._inertia * scale[:, 1:2]  # inertia, all axes: *U(inertia_scale)
        p.thrust_scale[env_ids] = scale[:, 2:3]  # thrust polynomial: *U(thrust_scale)
        # both motor time constants: *U(motor_tau_scale)
        p.alpha_up[env_ids] = torch.exp(-self.cfg.dt / (rc.time_constant_up * scale[:, 3:4]))
        p.alpha_down[env_ids] = torch.exp(-self.cfg.dt / (rc.time_constant_down * scale[:, 3:4]))

    def _nominal_params(self) -> QuadParams:
        n, dev, b, rc, dt = self.num_envs, self.device, self.cfg.body, self.cfg.rotors, self.cfg.dt

        def full(v: float) -> Tensor:
            return torch.full((n, 1), v, device=dev)

        inertia = torch.tensor(b.inertia, device=dev).unsqueeze(-1).repeat(1, n).T  # (N, 3) view of (3, N)
        return QuadParams(mass=full(b.mass), inertia=inertia,
                          thrust_scale=full(1.0), alpha_up=full(math.exp(-dt / rc.time_constant_up)),
                          alpha_down=full(math.exp(-dt / rc.time_constant_down)))

    def _hover_rpm(self, env_ids: Tensor) -> Tensor:
        """(K, 1) RPM at which each env's four rotors carry its weight."""
        p = self.params
        weight = p.mass[env_ids] * self.cfg.gravity / 4.0
        return hover_rpm(weight, self.cfg.rotors, p.thrust_scale[env_ids])

    def _check_reset(self, env_ids: Tensor, pos_w: Tensor, quat_w: Tensor, vel_w: Tensor,
                     ang_vel_b: Tensor, rotor_rpm: Tensor | None, check: bool) -> int:
        """Validate reset arguments; returns K. Shapes always; indices and values when ``check``."""
        if not isinstance(env_ids, Tensor) or env_ids.dim() != 1 or env_ids.dtype not in (torch.int64, torch.int32):
            raise DroneraceError("Quadrotor.reset: env_ids must be a 1-D integer tensor")
        k = env_ids.shape[0]
        named = {"pos_w": (pos_w, 3), "quat_w": (quat_w, 4), "vel_w": (vel_w, 3), "ang_vel_b": (ang_vel_b, 3)}
        if rotor_rpm is not None:
            named["rotor_rpm"] = (rotor_rpm, 4)
        for name, (t, width) in named.items():
            if not isinstance(t, Tensor) or tuple(t.shape) != (k, width):
                got = tuple(t.shape) if isinstance(t, Tensor) else type(t).__name__
                raise DroneraceError(f"Quadrotor.reset: {name} must have shape ({k}, {width}), got {got}")
        if not check or k == 0:
            return k
        ids = env_ids.to(self.device)
        sorted_ids = ids.sort().values
        values = torch.cat([t.to(self.device, torch.float32) for t, _ in named.values()], dim=-1)
        flags = torch.stack((
            (ids < 0).any() | (ids >= self.num_envs).any(),
            ~values.isfinite().all(),
            (quat_w.to(self.device, torch.float32).norm(dim=-1) < 1e-6).any(),
            (sorted_ids[1:] == sorted_ids[:-1]).any(),
        )).cpu()
        if flags[0]:
            raise DroneraceError(f"Quadrotor.reset: env_ids must lie in [0, {self.num_envs - 1}]")
        if flags[1]:
            raise DroneraceError("Quadrotor.reset: reset values contain NaN or inf")
        if flags[2]:
            raise DroneraceError("Quadrotor.reset: quat_w has a (near-)zero quaternion")
        if flags[3]:
            raise DroneraceError("Quadrotor.reset: env_ids contains duplicates")
        return k
