"""A scripted gate-following pilot: pure pursuit through gate centres via the rate controller.

Batched over envs, no learning. Per step: desired velocity toward the target gate centre ->
desired acceleration (P on velocity plus gravity, tilt-limited) -> desired body z-axis and
collective thrust -> attitude error -> body-rate set-point -> AETR through the inverse of the
simulator's stick rate curve and throttle chain. It proves the env end to end and is a baseline.
:class:`ScriptedPolicy` puts it behind the one policy interface (``policy(obs) -> actions``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch
from tensordict import TensorDict
from torch import Tensor

from dronerace.cfg import bounded
from dronerace.env.observations import gather_waypoint
from dronerace.sim.config import SimCfg
from dronerace.sim.controller import ControllerConsts, mix, stick_for_rate, throttle_curve
from dronerace.sim.frames import FLU_TO_FRD, quat_to_rotmat
from dronerace.sim.rotors import steady_rpm, thrust

if TYPE_CHECKING:  # the env imports nothing from here; only the annotation needs it
    from dronerace.env.racing_env import RacingEnv

_THROTTLE_GRID = 257
SCRIPTED = "scripted"
"""The policy string of the scripted pilot (``dronerace fly --policy``, ``dronerace eval --policy``)."""


@dataclass
class PursuitCfg:
    """Gains of the scripted pilot."""

    speed: float = bounded(6.0, 0.1, 30.0)
    """m/s: cruise speed toward the target gate centre."""
    k_vel: float = bounded(2.5, 0.0, 50.0)
    """1/s: desired acceleration per m/s of velocity error."""
    max_tilt: float = bounded(0.7, 0.05, 1.5)
    """rad: limit of the desired thrust direction from vertical."""
    k_att: float = bounded(8.0, 0.0, 100.0)
    """1/s: body rate per rad of attitude error."""
    max_rate: float = bounded(6.0, 0.1, 11.0)
    """rad/s: limit of the commanded body rate per axis."""


class PursuitPilot:
    """Holds the resolved controller constants and the thrust -> throttle table of one SimCfg."""

    def __init__(self, sim: SimCfg, cfg: PursuitCfg, device: torch.device | str):
        self.cfg = cfg
        self.mass = sim.body.mass
        self.gravity = sim.gravity
        self.consts = ControllerConsts.create(sim)
        # collective thrust of each throttle stick with zero RPY output (monotonic in the stick)
        self.sticks = torch.linspace(-1.0, 1.0, _THROTTLE_GRID, device=device)
        zero = torch.zeros_like(self.sticks)
        cmd = mix((zero, zero, zero), throttle_curve(self.sticks, self.consts), self.consts)
        self.thrusts = sum(thrust(steady_rpm(c, sim.rotors), sim.rotors) for c in cmd)

    def actions(self, pos_w: Tensor, vel_w: Tensor, quat_w: Tensor, aim_w: Tensor) -> Tensor:
        """AETR commands that fly toward ``aim_w``.

        Args:
            pos_w: (N, 3) m, world frame.
            vel_w: (N, 3) m/s, world frame.
            quat_w: (N, 4) (w, x, y, z), body -> world.
            aim_w: (N, 3) m, world frame: the point to fly through (target gate centre).

        Returns:
            (N, 4) AETR in [-1, 1].
        """
        c = self.cfg
        to_aim = aim_w - pos_w
        v_des = c.speed * to_aim / to_aim.norm(dim=-1, keepdim=True).clamp_min(1e-6)
        acc = c.k_vel * (v_des - vel_w)
        acc_z = (acc[:, 2] + self.gravity).clamp_min(0.2 * self.gravity)
        acc_h = acc[:, :2]
        h_max = acc_z * math.tan(c.max_tilt)
        acc_h = acc_h * (h_max / acc_h.norm(dim=-1).clamp_min(1e-6)).clamp(max=1.0).unsqueeze(-1)
        acc = torch.cat((acc_h, acc_z.unsqueeze(-1)), dim=-1)

        rot = quat_to_rotmat(quat_w)
        z_des = acc / acc.norm(dim=-1, keepdim=True)
        heading = torch.atan2(to_aim[:, 1], to_aim[:, 0])
        x_c = torch.stack((heading.cos(), heading.sin(), torch.zeros_like(heading)), dim=-1)
        y_des = torch.linalg.cross(z_des, x_c)
        y_des = y_des / y_des.norm(dim=-1, keepdim=True).clamp_min(1e-6)
        x_des = torch.linalg.cross(y_des, z_des)
        rot_des = torch.stack((x_des, y_des, z_des), dim=-1)
        # e_R = 1/2 vee(R_d^T R - R^T R_d), body frame; rate = -k e_R
        err = rot_des.transpose(-1, -2) @ rot - rot.transpose(-1, -2) @ rot_des
        e_r = 0.5 * torch.stack((err[:, 2, 1], err[:, 0, 2], err[:, 1, 0]), dim=-1)
        rate_b = (-c.k_att * e_r).clamp(-c.max_rate, c.max_rate)
        roll, pitch, yaw = stick_for_rate(tuple((rate_b * rate_b.new_tensor(FLU_TO_FRD)).unbind(-1)), self.consts)

        collective = self.mass * (acc * rot[:, :, 2]).sum(-1)
        idx = torch.searchsorted(self.thrusts, collective.contiguous()).clamp(1, _THROTTLE_GRID - 1)
        lo, hi = self.thrusts[idx - 1], self.thrusts[idx]
        frac = ((collective - lo) / (hi - lo)).clamp(0.0, 1.0)
        throttle = self.sticks[idx - 1] + frac * (self.sticks[idx] - self.sticks[idx - 1])
        return torch.stack((roll, pitch, throttle, yaw), dim=-1).clamp(-1.0, 1.0)


class ScriptedPolicy:
    """The pursuit pilot behind the policy interface ``policy(obs) -> (N, 4) actions``.

    A privileged baseline bound to one env: it flies from the env's true drone state and target
    waypoint, not from the observation it is handed.
    """

    def __init__(self, env: RacingEnv, cfg: PursuitCfg | None = None) -> None:
        """``env``: the env it flies; ``cfg``: the pilot's gains (default :class:`PursuitCfg`)."""
        self.env = env
        self.pilot = PursuitPilot(env.cfg.sim, cfg or PursuitCfg(), env.device)

    def __call__(self, obs: TensorDict) -> Tensor:
        """(N, 4) AETR toward the target gate centre of each env; ``obs`` is not read."""
        env, s = self.env, self.env.quad.state
        aim_w = gather_waypoint(env.world.waypoints.pos_w, env.state.target.clamp(max=env.num_tracked))
        return self.pilot.actions(s.pos_w, s.vel_w, s.quat_w, aim_w)
