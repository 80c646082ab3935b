"""Structured segment kinds (not in the paper), the obstacle side (configs:
:mod:`dronerace.world.kind_config`; the kind of each env: :func:`dronerace.world.kinds.draw_kinds`).

* ``line_poles``: a cylinder across the straight line of each flown segment, between the gate boxes.
* ``frames``: a wall round each barred gate, the gate box its window; the vertical kind's floor is the
  same wall round its vertical gate.
* ``low``: the ground, the side walls and the ceiling a small gap beyond the gates.

The ``cages`` and ``walls`` kinds are the obstacle manager's cages and blockers, drawn on every gate or
segment of their envs. Every obstacle of a kind is active with probability the env's density scale u
(clamped to 1), as the cages and blockers are.

Frames, floors, ground and walls stay out of every waypoint's keep-free box
(:func:`dronerace.world.gate_box.keep_free_boxes`); the line obstacles may stand in it, off the gate box.
"""

from __future__ import annotations

import torch
from torch import Tensor

from dronerace.sim.frames import quat_mul, quat_rotate, quat_to_rotmat, rot_x
from dronerace.world import shapes
from dronerace.world.gate_box import Boxes
from dronerace.world.kind_config import FramesCfg, LinePolesCfg, LowCfg
from dronerace.world.sampling import uniform
from dronerace.world.shapes import Prims


def place_line_poles(cfg: LinePolesCfg, seg_pos_w: Tensor, seg_quat_w: Tensor, gap_lo: Tensor, gap_hi: Tensor,
                     prob: Tensor, gen: torch.Generator) -> tuple[Prims, Tensor]:
    """One pole across the straight line of each segment, in the gap [gap_lo, gap_hi] along it.

    In the segment frame (x toward the next waypoint) the pole lies along Rx(τ) z, τ ~ U(±tilt), so it
    stays perpendicular to the line; its centre is at x ~ U(gap_lo + radius, gap_hi - radius), moved
    U(±offset) along Rx(τ) y, so its axis passes that far from the line.

    Args:
        seg_pos_w: (N, S, 3) m, world frame: segment starts (waypoint j).
        seg_quat_w: (N, S, 4): segment frames.
        gap_lo, gap_hi: (N, S) m from the segment start: where the pole may reach along the line.
        prob: (N, S): probability that a pole is active.

    Returns:
        The cylinders (N, S, 1) in the world frame and active (N, S): drawn, where the gap holds the pole.
    """
    n, s = gap_lo.shape
    dev = gap_lo.device
    radius = uniform(gen, (n, s), *cfg.radius, dev)
    length = uniform(gen, (n, s), *cfg.length, dev)
    lo, hi = gap_lo + radius, gap_hi - radius
    x = uniform(gen, (n, s), lo, torch.maximum(hi, lo), dev)
    tilt = uniform(gen, (n, s), -cfg.tilt, cfg.tilt, dev)
    offset = uniform(gen, (n, s), -cfg.offset, cfg.offset, dev)
    local = torch.stack((x, offset * tilt.cos(), offset * tilt.sin()), -1)
    pole = shapes.cylinder(radius, length).transform(seg_pos_w + quat_rotate(seg_quat_w, local),
                                                     quat_mul(seg_quat_w, rot_x(tilt)))
    return pole, (uniform(gen, (n, s), 0.0, 1.0, dev) < prob) & (hi >= lo)


def place_frames(cfg: FramesCfg, pos_w: Tensor, quat_w: Tensor, gate_half: Tensor, gate_ids: Tensor, boxes: Boxes,
                 prob: Tensor, gen: torch.Generator) -> tuple[Prims, Tensor]:
    """A wall round each of K gates, in its plane, its window the gate box, its border U(``border``).

    A wall is dropped where the keep-free box of another waypoint reaches within ``depth`` / 2 of the
    gate plane, so that it cuts no other gate nor the approach to one.

    Args:
        pos_w: (N, K, 3) m, world frame; quat_w: (N, K, 4): the gates.
        gate_half: (N, K, 3) m, their gate boxes' half extents.
        gate_ids: (K,) long, their waypoint indices.
        boxes: the keep-free boxes of all G waypoints (:func:`keep_free_boxes`).
        prob: (N, K): probability that a wall is active.

    Returns:
        The frames (N, K, 4), world frame, and active (N, K).
    """
    n, k = prob.shape
    dev = prob.device
    normal = quat_to_rotmat(quat_w)[..., 0]  # (N, K, 3)
    others = Boxes(boxes.centre_w.unsqueeze(1), boxes.axes_w.unsqueeze(1), boxes.half.unsqueeze(1))  # (N, 1, G)
    along = ((others.centre_w - pos_w.unsqueeze(2)) * normal.unsqueeze(2)).sum(-1).abs()  # (N, K, G)
    clear = along - others.support(normal.unsqueeze(2)) > 0.5 * cfg.depth
    own = torch.arange(boxes.half.shape[1], device=dev) == gate_ids.unsqueeze(-1)  # (K, G)
    inner = 2.0 * gate_half[..., 1:]
    outer = inner + 2.0 * uniform(gen, (n, k, 2), *cfg.border, dev)
    frame = shapes.hollow_cuboid(torch.full((n, k), cfg.depth, device=dev), inner, outer).transform(pos_w, quat_w)
    return frame, (uniform(gen, (n, k), 0.0, 1.0, dev) < prob) & (clear | own).all(-1)


def close_in(cfg: LowCfg, boxes: Boxes, on: Tensor, ground_z: Tensor, bounds_lo_w: Tensor, bounds_hi_w: Tensor,
             ground: bool, gen: torch.Generator) -> tuple[Tensor, Tensor, Tensor]:
    """The ground, the x and y walls and the ceiling of the ``low`` envs a gap beyond the keep-free boxes.

    Args:
        boxes: keep-free boxes of all G waypoints.
        on: (N,) bool, the envs of the ``low`` kind.
        ground_z: (N,) m, the obstacle manager's ground top (kept where ``ground`` is False).
        bounds_lo_w, bounds_hi_w: (N, 3) m, world frame: the virtual walls; the low envs' close in, never out.

    Returns:
        ground_z (N,), bounds_lo_w (N, 3), bounds_hi_w (N, 3).
    """
    n, dev = on.shape[0], on.device
    eye = torch.eye(3, device=dev)
    lowest = torch.stack([boxes.centre_w[..., a] - boxes.support(eye[a]) for a in range(3)], -1).amin(1)
    highest = torch.stack([boxes.centre_w[..., a] + boxes.support(eye[a]) for a in range(3)], -1).amax(1)
    gap_lo = uniform(gen, (n, 2), *cfg.bounds_gap, dev)  # x, y walls below the track
    gap_hi = uniform(gen, (n, 3), *cfg.bounds_gap, dev)  # x, y walls above it and the ceiling
    lo, hi = bounds_lo_w.clone(), bounds_hi_w.clone()
    lo[:, :2] = torch.maximum(lo[:, :2], lowest[:, :2] - gap_lo)
    hi = torch.minimum(hi, highest + gap_hi)
    keep = on.unsqueeze(-1)
    if ground:
        ground_z = torch.where(on, lowest[:, 2] - uniform(gen, (n,), *cfg.ground_gap, dev), ground_z)
    return ground_z, torch.where(keep, lo, bounds_lo_w), torch.where(keep, hi, bounds_hi_w)

