"""The gate box: the extent of a waypoint's gate, bars included, and the box kept free in front of it.

A waypoint's **gate box** is centred on it, in its frame (x normal, y width, z height): half extents
``gate_depth`` / 2 and max(w / 2 + bar width, bar length / 2), max(h / 2 + bar width, bar length / 2),
so it holds the bars whatever their length. Its **keep-free box** is the gate box stretched
``approach`` m forward (along -x), where the drone lines up with the gate before passing it.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.sim.frames import quat_to_rotmat
from dronerace.world.config import ObstacleCfg


@dataclass
class Boxes:
    """Oriented boxes, batched."""

    centre_w: Tensor
    """(..., 3) m, world frame."""
    axes_w: Tensor
    """(..., 3, 3): columns = the box axes in the world frame."""
    half: Tensor
    """(..., 3) m: half extents along those axes."""

    def support(self, direction: Tensor) -> Tensor:
        """:func:`box_support` of these boxes."""
        return box_support(self.axes_w, self.half, direction)


def box_support(axes_w: Tensor, half: Tensor, direction: Tensor) -> Tensor:
    """Half extent of boxes along unit directions: Σ_i |axis_i · direction| half_i.

    axes_w: (..., 3, 3) columns = box axes; half: (..., 3) m; direction: (..., 3) unit, world frame; all
    broadcasting. Returns (...) m.
    """
    return ((axes_w * direction.unsqueeze(-1)).sum(-2).abs() * half).sum(-1)


def gate_half_extents(width: Tensor, height: Tensor, cfg: ObstacleCfg) -> Tensor:
    """Half extents of a waypoint's gate box, bars included, in its frame (x normal, y width, z height).

    width, height: (...) m. Returns (..., 3) m.
    """
    half_bar = 0.5 * cfg.gate_bar_length
    return torch.stack((torch.full_like(width, 0.5 * cfg.gate_depth),
                        (0.5 * width + cfg.gate_bar_width).clamp_min(half_bar),
                        (0.5 * height + cfg.gate_bar_width).clamp_min(half_bar)), -1)


def gate_reach(quat_w: Tensor, width: Tensor, height: Tensor, cfg: ObstacleCfg, x_seg: Tensor) -> Tensor:
    """Extent of each waypoint's gate box (bars included) along the segment axes that start and end there.

    quat_w: (N, S+1, 4) waypoints 0..S; width, height: (N, S+1) m; x_seg: (N, S, 3) unit segment axes.
    Returns (N, S, 2) m: the support of waypoint j's gate box along x_seg_j and of waypoint j+1's along it.
    """
    half = gate_half_extents(width, height, cfg)
    axes = quat_to_rotmat(quat_w)  # (N, S+1, 3, 3), columns = gate axes in world
    return torch.stack((box_support(axes[:, :-1], half[:, :-1], x_seg), box_support(axes[:, 1:], half[:, 1:], x_seg)),
                       -1)


def keep_free_boxes(pos_w: Tensor, quat_w: Tensor, gate_half: Tensor, approach: float) -> Boxes:
    """The keep-free box of every waypoint (module docstring).

    pos_w: (N, G, 3) m, world frame; quat_w: (N, G, 4) waypoint -> world; gate_half: (N, G, 3) m from
    :func:`gate_half_extents`; approach: m. Returns (N, G) boxes.
    """
    axes = quat_to_rotmat(quat_w)
    half = gate_half.clone()
    half[..., 0] += 0.5 * approach
    return Boxes(centre_w=pos_w - 0.5 * approach * axes[..., 0], axes_w=axes, half=half)
