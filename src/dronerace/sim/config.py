"""Simulator configuration: the ``SimCfg`` tree. Defaults are the trained "Kingfisher 250" values.

Frames are defined in :mod:`dronerace.sim.frames`. Controller, rotor geometry and rotor torques
are FRD; the rigid-body state is world / FLU.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from dronerace.cfg import Validated, bounded, check_ordered
from dronerace.errors import ConfigError


class Integrator(str, enum.Enum):
    """Rigid-body integration scheme (rotor lag is always the exact discrete first-order step)."""

    EULER = "euler"
    """Semi-implicit Euler: velocities first, then positions/attitude with the new velocities."""
    RK4 = "rk4"
    """Classical Runge-Kutta 4 on (p, q, v, w) with the actuator wrench held over the substep."""


class Backend(str, enum.Enum):
    """Implementation of the env step (both compute the same model; they agree to float32 round-off)."""

    TORCH = "torch"
    """PyTorch ops (:mod:`dronerace.sim.pipeline`), eager or ``compile: true``: the reference."""
    WARP = "warp"
    """One Warp kernel per env step, one thread per env (:mod:`dronerace.sim.step_warp`): no
    per-op overhead and no compile warm-up per process (Warp caches the kernel on disk)."""


class RotorInit(str, enum.Enum):
    """Rotor speed after :meth:`Quadrotor.reset` when no explicit ``rotor_rpm`` is given."""

    ZERO = "zero"
    """Motors stopped, as in the original code (the drone must spin up first, tau = 33 ms)."""
    HOVER = "hover"
    """Each rotor at the speed whose thrust carries this env's weight (per-env mass/thrust)."""


@dataclass
class BodyCfg(Validated):
    """Rigid body and Quad-X arm geometry."""

    mass: float = bounded(0.76, 0.01, 100.0)
    """kg. The trained config value (the original preset says 0.752)."""
    inertia: tuple[float, float, float] = bounded((0.0025, 0.0021, 0.0043), 1e-7, 10.0)
    """kg m^2, diagonal (principal axes = body axes, CoM at the body origin)."""
    arm_length: float = bounded(0.125, 0.01, 2.0)
    """m, centre to rotor axis."""
    front_arm_angle: float = bounded(1.780236, 0.1, 3.0)
    """rad, angle between the two front arms (102 deg)."""


@dataclass
class RotorCfg(Validated):
    """Motor/propeller model: command -> steady RPM -> first-order lag -> thrust and drag torque."""

    rpm_coef_quad: float = bounded(-13421.95, -1e6, 1e6)
    """RPM, u^2 coefficient of the steady-state speed Omega_ss(u), u in [0, 1]."""
    rpm_coef_lin: float = bounded(37877.42, 0.0, 1e6)
    """RPM, u coefficient of Omega_ss(u)."""
    thrust_coef_quad: float = bounded(2.1549e-8, 0.0, 1.0)
    """N / RPM^2, thrust f = a Omega^2 + b Omega (along -z FRD)."""
    thrust_coef_lin: float = bounded(-4.5101e-5, -1.0, 1.0)
    """N / RPM."""
    torque_coef_quad: float = bounded(4.74078e-10, 0.0, 1.0)
    """N m / RPM^2, drag torque tau = c Omega^2 + d Omega about FRD z, signed -zeta_i."""
    torque_coef_lin: float = bounded(-9.92222e-7, -1.0, 1.0)
    """N m / RPM."""
    time_constant_up: float = bounded(0.033, 1e-4, 1.0)
    """s, spin-up first-order time constant."""
    time_constant_down: float = bounded(0.033, 1e-4, 1.0)
    """s, slow-down first-order time constant."""
    rotor_inertia: float = bounded(9.3575e-6, 0.0, 1.0)
    """kg m^2, spinning-part inertia about the rotor axis (reaction torque J_r dOmega/dt)."""
    directions: tuple[float, float, float, float] = bounded((1.0, -1.0, -1.0, 1.0), -1.0, 1.0)
    """Spin direction zeta_i of rotors 0..3 (rear-right, front-right, rear-left, front-left), +-1."""
    extra_step_delay: bool = True
    """True: the lag tracks the steady speed of the previous substep's command (the original's 4 ms
    extra delay); False: it tracks the current command."""


@dataclass
class DragCfg(Validated):
    """Body drag f = -1/2 rho A_t (C0 v|v| + C1 v), tau = -1/2 rho A_r (C2 w|w| + C3 w), per body axis."""

    air_density: float = bounded(1.204, 0.0, 10.0)
    """kg/m^3."""
    area_trans: tuple[float, float, float] = bounded((0.015, 0.015, 0.03), 0.0, 10.0)
    """m^2, effective translational areas per body axis."""
    area_rot: tuple[float, float, float] = bounded((0.01, 0.01, 0.01), 0.0, 10.0)
    """m^2 (m^5 effective), rotational drag areas per body axis."""
    c0: tuple[float, float, float] = bounded((1.04, 1.04, 1.04), 0.0, 100.0)
    """Quadratic translational coefficients."""
    c1: tuple[float, float, float] = bounded((0.0, 0.0, 0.0), 0.0, 100.0)
    """s/m, linear translational coefficients."""
    c2: tuple[float, float, float] = bounded((0.0, 0.0, 0.0), 0.0, 100.0)
    """Quadratic rotational coefficients (0: rotational drag off, as trained)."""
    c3: tuple[float, float, float] = bounded((0.0, 0.0, 0.0), 0.0, 100.0)
    """Linear rotational coefficients (0 as trained)."""


@dataclass
class ControllerCfg(Validated):
    """Betaflight-style rate controller; per-axis tuples are (roll, pitch, yaw) in FRD."""

    center_rate_dps: tuple[float, float, float] = bounded((100.0, 100.0, 100.0), 0.0, 2000.0)
    """deg/s, stick-centre sensitivity c of the rate curve."""
    max_rate_dps: tuple[float, float, float] = bounded((670.0, 670.0, 670.0), 1.0, 2000.0)
    """deg/s, rate at full stick m (must be >= center_rate_dps)."""
    expo: tuple[float, float, float] = bounded((0.0, 0.0, 0.0), 0.0, 1.0)
    """Rate-curve expo g (weight of x^6 vs x^2)."""
    kp: tuple[float, float, float] = bounded((70.0, 70.0, 125.0), 0.0, 1e4)
    """1/(rad/s) in mixer units x1000, proportional gains on the rate error."""
    ki: tuple[float, float, float] = bounded((0.5, 0.5, 25.0), 0.0, 1e4)
    """Integral gains on the error summed once per 4 ms step (the original's unit)."""
    kd: tuple[float, float, float] = bounded((1.0, 1.0, 0.0), 0.0, 1e4)
    """s, derivative gains on the measured rate (not the error)."""
    iterm_limit: float = bounded(5.0, 0.0, 1e4)
    """rad/s x steps, clamp of the error sum per axis."""
    d_lpf_hz: float = bounded(1000.0, 1.0, 1e5)
    """Hz, first-order low-pass cutoff on the D term."""
    pid_sum_limit: float = bounded(1000.0, 0.0, 1e5)
    """Clamp of the PID sum per axis before scaling."""
    mixer_scale: float = bounded(1000.0, 1.0, 1e5)
    """Divisor from PID sum to mixer units."""
    thrust_linearization: float = bounded(0.4, 0.0, 1.0)
    """Thrust linearization gain G (both steps)."""
    idle: float = bounded(0.05, 0.0, 0.5)
    """Motor command at zero mixer output; commands span [idle, 1]."""

    def check(self, source: str, prefix: str) -> None:
        for axis, (c, m) in enumerate(zip(self.center_rate_dps, self.max_rate_dps)):
            if m < c:
                raise ConfigError(f"{source}: {prefix}max_rate_dps[{axis}]: {m:g} is below "
                                  f"center_rate_dps[{axis}] = {c:g}")


@dataclass
class RandomizationCfg(Validated):
    """Per-env multiplicative domain randomization, U(lo, hi) each; (1, 1) switches a term off."""

    mass_scale: tuple[float, float] = bounded((1.0, 1.0), 0.1, 10.0)
    """mass *= U(lo, hi)."""
    inertia_scale: tuple[float, float] = bounded((1.0, 1.0), 0.1, 10.0)
    """inertia (all three axes together) *= U(lo, hi)."""
    thrust_scale: tuple[float, float] = bounded((1.0, 1.0), 0.1, 10.0)
    """thrust coefficients *= U(lo, hi)."""
    motor_tau_scale: tuple[float, float] = bounded((1.0, 1.0), 0.1, 10.0)
    """both motor time constants *= U(lo, hi)."""

    def check(self, source: str, prefix: str) -> None:
        for name in self.__dataclass_fields__:
            check_ordered(f"{prefix}{name}", getattr(self, name), source)


@dataclass
class SimCfg(Validated):
    """Quadrotor simulator: body, rotors, drag, controller, timing, integration and randomization."""

    dt: float = bounded(0.004, 1e-4, 0.05)
    """s, physics and rate-controller step (250 Hz)."""
    substeps: int = bounded(10, 1, 100)
    """Physics substeps per action (10 -> 25 Hz actions)."""
    gravity: float = bounded(9.81, 0.0, 100.0)
    """m/s^2, along world -z."""
    integrator: Integrator = Integrator.EULER
    """Rigid-body integrator: euler (semi-implicit, default) or rk4."""
    rotor_init: RotorInit = RotorInit.ZERO
    """Rotor speed after reset: zero (original) or hover."""
    floor_z: float | None = bounded(None, -1e4, 1e4)
    """m, optional world floor: the body is kept at z >= floor_z with no downward velocity there
    (a resting support for take-off, not a collision model); null (default) = no floor."""
    safe_action: tuple[float, float, float, float] = bounded((0.0, 0.0, -1.0, 0.0), -1.0, 1.0)
    """AETR that replaces NaN/inf action elements (default: zero rates, idle throttle)."""
    compile: bool = False
    """True: run the step through torch.compile (first call compiles for many seconds); backend torch only."""
    backend: Backend = Backend.TORCH
    """Step implementation: torch (default, the reference) or warp (fastest for small N; see
    docs/simulator.md, performance notes)."""
    warp_cpu_threads: int = bounded(1, 1, 64)
    """OS threads that share the envs of a CPU warp step (backend warp only)."""
    body: BodyCfg = field(default_factory=BodyCfg)
    rotors: RotorCfg = field(default_factory=RotorCfg)
    drag: DragCfg = field(default_factory=DragCfg)
    controller: ControllerCfg = field(default_factory=ControllerCfg)
    randomization: RandomizationCfg = field(default_factory=RandomizationCfg)

    @property
    def step_dt(self) -> float:
        """s: one env (policy) step, ``dt * substeps``."""
        return self.dt * self.substeps

    def check(self, source: str, prefix: str) -> None:
        bad = [d for d in self.rotors.directions if d not in (-1.0, 1.0)]
        if bad:
            raise ConfigError(f"{source}: {prefix}rotors.directions: each must be +1 or -1, "
                              f"got {self.rotors.directions}")
        if self.compile and self.backend is Backend.WARP:
            raise ConfigError(f"{source}: {prefix}compile: true applies to backend torch only (backend warp needs "
                              "no compile)")

