"""Termination terms, each (N,) bool, resolved at physics-substep resolution (reference §7.2).

The episode ends at the first event along the substeps: a crash (contact or leaving the bounds)
at substep k cuts the path there, so waypoints behind k are not passed and a finish needs its
crossing before k. Timeout is a truncation (``extras["time_outs"]``), the others are terminal.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor


@dataclass
class Terminations:
    """Why each env's episode ended this step; at most one flag is set per env."""

    collision: Tensor
    """(N,) bool: contact with an obstacle, a gate or the ground."""
    out_of_bounds: Tensor
    """(N,) bool: left the world box (virtual walls), checked at every substep."""
    invalid_action: Tensor
    """(N,) bool: the action had a NaN or inf entry (the env is ended, the others are untouched)."""
    finish: Tensor
    """(N,) bool: the last tracked waypoint was passed."""
    timeout: Tensor
    """(N,) bool: the time limit was reached (a truncation, not a terminal state)."""

    @property
    def crashed(self) -> Tensor:
        """(N,) bool: the crash events that earn the collision reward."""
        return self.collision | self.out_of_bounds

    @property
    def done(self) -> Tensor:
        """(N,) bool: the episode ended."""
        return self.crashed | self.invalid_action | self.finish | self.timeout

    def as_dict(self) -> dict[str, Tensor]:
        """Name -> flag, for the ``Episode_Termination/<name>`` logs."""
        return {"collision": self.collision, "out_of_bounds": self.out_of_bounds,
                "invalid_action": self.invalid_action, "finish": self.finish, "timeout": self.timeout}


def first_substep(flags: Tensor) -> Tensor:
    """Index of the first True along the substeps, S where none. flags: (N, S) bool. Returns (N,) long."""
    num = flags.shape[1]
    steps = torch.arange(num, device=flags.device).expand_as(flags)
    return torch.where(flags, steps, num).amin(dim=1)


def valid_segments(crash_substep: Tensor, num_substeps: int) -> Tensor:
    """Segments flown before the crash. crash_substep: (N,) long (S = none). Returns (N, S) bool."""
    return torch.arange(num_substeps, device=crash_substep.device) < crash_substep.unsqueeze(1)


def resolve(collision_substep: Tensor, oob_substep: Tensor, invalid_action: Tensor, finished: Tensor,
            episode_steps: Tensor, max_steps: int, num_substeps: int) -> Terminations:
    """Combine the events of one step into exclusive termination reasons.

    Args:
        collision_substep: (N,) long, first substep in contact, S = none.
        oob_substep: (N,) long, first substep outside the bounds, S = none.
        invalid_action: (N,) bool.
        finished: (N,) bool, the last tracked waypoint was passed before any crash substep.
        episode_steps: (N,) long, steps taken in this episode including this one.
        max_steps: episode length in steps.
        num_substeps: S.
    """
    # A finish counts only when its crossing came before the crash (crossings after it are masked).
    alive = ~invalid_action & ~finished
    contact = (collision_substep < num_substeps) & (collision_substep <= oob_substep) & alive
    oob = (oob_substep < num_substeps) & ~contact & alive
    finish = finished & ~invalid_action
    timeout = (episode_steps >= max_steps) & ~(contact | oob | finish | invalid_action)
    return Terminations(collision=contact, out_of_bounds=oob, invalid_action=invalid_action,
                        finish=finish, timeout=timeout)
