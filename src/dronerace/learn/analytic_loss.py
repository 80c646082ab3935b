"""The differentiable training loss of the analytic-gradient learner, term by term, from exact geometry.

Each term is a pure function of one policy step, (N,) per env, and is training-only: the policy
never reads the geometry it is computed from. :data:`TERMS` names them once; the learner weights
them with ``analytic.weights`` and logs each as ``Loss/<term>``.

* ``progress``: minus the distance flown toward the target gate in the step, ``-dt v . u``, with
  ``u`` the unit vector (held fixed) from the drone to the aim point: the nearest point of the
  gate's pass region (its opening shrunk by ``gate_margin`` on every side, in the gate plane)
  moved ``lead`` m along the gate's normal, so that near the gate it points through it. A
  potential (the distance to the target) would telescope over a window and, at each gate
  passed, reward being far from the next one; this per-step term does not. Zero on a step that
  ends the episode.
* ``obstacle``: ``relu(1 - c / safe)^2`` of the clearance ``c`` of the drone's bounding sphere to
  the nearest obstacle or gate bar (exact signed distance, :func:`dronerace.world.distance.signed_distance`).
* ``ground``: the same of the height of the bounding sphere above the ground.
* ``bounds``: the same of the distance to the nearest face of the world's bounds, per axis, summed.
* ``smooth``: ``|a_t - a_{t-1}|^2``, the command change.
* ``action_bound``: ``sum relu(|a| - 1)^2``, the action mean beyond the sticks' range (the sticks
  clip there, and so does the gradient).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.sim.frames import quat_rotate, quat_rotate_inv
from dronerace.world.distance import nearest_primitives, signed_distance
from dronerace.world.scene import Scene

TERMS = ("progress", "obstacle", "ground", "bounds", "smooth", "action_bound")
"""The loss terms, in logging order."""


@dataclass(frozen=True)
class Gate:
    """The target gate of each env.

    pos_w: (N, 3) m, world frame, centre. quat_w: (N, 4) (w, x, y, z), gate -> world (x = pass
    normal). width, height: (N,) m, the opening.
    """

    pos_w: Tensor
    quat_w: Tensor
    width: Tensor
    height: Tensor


def aim_point(pos_w: Tensor, gate: Gate, margin: float, lead: float) -> Tensor:
    """Where to fly toward: the nearest point of each gate's pass region, ``lead`` m beyond its plane.

    Args:
        pos_w: (N, 3) m, world frame.
        gate: the gates (N envs).
        margin: m, the pass region keeps this far from every bar (at most half the opening).
        lead: m, along the gate's normal (its pass direction).

    Returns:
        (N, 3) m, world frame.
    """
    local = quat_rotate_inv(gate.quat_w, pos_w - gate.pos_w)  # gate frame: x normal, y width, z height
    half_y = (0.5 * gate.width - margin).clamp_min(0.0)
    half_z = (0.5 * gate.height - margin).clamp_min(0.0)
    aim = torch.stack((torch.full_like(half_y, lead), torch.maximum(torch.minimum(local[:, 1], half_y), -half_y),
                       torch.maximum(torch.minimum(local[:, 2], half_z), -half_z)), -1)
    return gate.pos_w + quat_rotate(gate.quat_w, aim)


def progress_term(pos_w: Tensor, vel_w: Tensor, aim_w: Tensor, dt: float, counts: Tensor) -> Tensor:
    """(N,) m, minus the distance flown toward ``aim_w`` in ``dt`` s where ``counts`` (N,) bool, else 0.

    pos_w, vel_w, aim_w: (N, 3) world frame (m, m/s, m); the direction is held fixed (no gradient).
    """
    u = torch.nn.functional.normalize(aim_w - pos_w, dim=-1).detach()
    return torch.where(counts, -dt * (vel_w * u).sum(-1), torch.zeros_like(pos_w[:, 0]))


def barrier(gap: Tensor, safe: float) -> Tensor:
    """``relu(1 - gap / safe)^2``: 0 beyond ``safe`` m, 1 at contact, growing inside. gap: (...) m."""
    return (1.0 - gap / safe).clamp_min(0.0).square()


def obstacle_term(scene: Scene, pos_w: Tensor, radius: float, safe: float) -> Tensor:
    """(N,) :func:`barrier` of the bounding sphere's clearance to the nearest active primitive (0 without any).

    The nearest primitive is found without gradient (:func:`~dronerace.world.distance.nearest_primitives`),
    and only its exact signed distance is differentiated: the gradient of the minimum is the
    nearest one's anyway, at an eighth of the cost of differentiating every primitive's.
    """
    if scene.num_prims == 0:
        return torch.zeros_like(pos_w[:, 0])
    with torch.no_grad():
        sd, idx = nearest_primitives(scene, pos_w, 1)
    near = scene.gather(idx)
    near.active = torch.isfinite(sd)
    gap = signed_distance(near, pos_w.unsqueeze(1))[:, 0] - radius
    return barrier(gap, safe)


def ground_term(pos_w: Tensor, ground_z: Tensor, radius: float, safe: float) -> Tensor:
    """(N,) :func:`barrier` of the bounding sphere's height above the ground (ground_z (N,) m; -inf: none)."""
    return barrier(pos_w[:, 2] - radius - ground_z, safe)


def bounds_term(pos_w: Tensor, lo_w: Tensor, hi_w: Tensor, radius: float, safe: float) -> Tensor:
    """(N,) :func:`barrier` of the bounding sphere's distance to each face of the bounds (N, 3) m, summed."""
    gaps = torch.cat((pos_w - lo_w, hi_w - pos_w), -1) - radius
    return barrier(gaps, safe).sum(-1)


def smooth_term(action: Tensor, prev_action: Tensor) -> Tensor:
    """(N,) squared command change. action, prev_action: (N, 4) AETR."""
    return (action - prev_action).square().sum(-1)


def action_bound_term(action: Tensor) -> Tensor:
    """(N,) squared excess of the action mean beyond [-1, 1]. action: (N, 4)."""
    return (action.abs() - 1.0).clamp_min(0.0).square().sum(-1)
