"""Motor and propeller model: command -> steady RPM -> first-order lag -> thrust and drag torque.

Rotor geometry and torques are FRD (see :mod:`dronerace.sim.frames`); the rotor order is
Betaflight Quad-X motors 1..4: rear-right, front-right, rear-left, front-left.
"""

from __future__ import annotations

import math

from torch import Tensor

from dronerace.sim.config import BodyCfg, RotorCfg

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
"""rad/s per RPM."""


def reaction_coef(cfg: RotorCfg, dt: float) -> float:
    """N m per RPM of rotor speed change over one substep of ``dt`` s: J_r * 2 pi / 60 / dt (the
    reaction torque of the rotor acceleration, J_r dOmega/dt)."""
    return cfg.rotor_inertia * RPM_TO_RAD_S / dt


def rotor_positions_frd(body: BodyCfg) -> tuple[tuple[float, float], ...]:
    """(x, y) m of rotors 0..3 in FRD from the arm length and the front-arm angle (z = 0)."""
    x = body.arm_length * math.cos(0.5 * body.front_arm_angle)
    y = body.arm_length * math.sin(0.5 * body.front_arm_angle)
    return ((-x, y), (x, y), (-x, -y), (x, -y))


def steady_rpm(cmd: Tensor, cfg: RotorCfg) -> Tensor:
    """Steady-state rotor speed of a motor command.

    Args:
        cmd: (...) motor command in [0, 1].

    Returns:
        (...) RPM, ``a u^2 + b u``.
    """
    return (cfg.rpm_coef_quad * cmd + cfg.rpm_coef_lin) * cmd


def lag_step(rpm: Tensor, target: Tensor, alpha_up: Tensor, alpha_down: Tensor) -> Tensor:
    """Speed change over one step of the exact discrete first-order lag.

    Args:
        rpm: (N, 4) RPM, current speed.
        target: (N, 4) RPM, steady-state speed being tracked.
        alpha_up: (N, 1) exp(-dt / tau_up), used where the rotor speeds up.
        alpha_down: (N, 1) exp(-dt / tau_down), used where it slows down.

    Returns:
        (N, 4) RPM, ``(1 - alpha) (target - rpm)``.
    """
    diff = target - rpm
    alpha = alpha_up.where(diff >= 0, alpha_down)
    return (1.0 - alpha) * diff


def thrust(rpm: Tensor, cfg: RotorCfg) -> Tensor:
    """Propeller thrust (along -z FRD, i.e. body up) of rotor speeds. rpm: (...) RPM. Returns (...) N."""
    return (cfg.thrust_coef_quad * rpm + cfg.thrust_coef_lin) * rpm


def drag_torque(rpm: Tensor, cfg: RotorCfg) -> Tensor:
    """Propeller drag-torque magnitude of rotor speeds. rpm: (...) RPM. Returns (...) N m (sign: -zeta_i about FRD z)."""
    return (cfg.torque_coef_quad * rpm + cfg.torque_coef_lin) * rpm


def hover_rpm(weight_per_rotor: Tensor | float, cfg: RotorCfg,
              thrust_scale: Tensor | float = 1.0) -> Tensor | float:
    """Rotor speed whose thrust equals ``weight_per_rotor`` (N): the positive root of a W^2 + b W = f."""
    a = cfg.thrust_coef_quad * thrust_scale
    b = cfg.thrust_coef_lin * thrust_scale
    return (-b + (b * b + 4.0 * a * weight_per_rotor) ** 0.5) / (2.0 * a)
