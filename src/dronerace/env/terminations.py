"""Termination reasons, one :class:`Termination` code per env, resolved at physics-substep resolution
(reference §7.2).

The episode ends at the first event along the substeps: a crash (contact or leaving the bounds)
at substep k cuts the path there, so waypoints behind k are not passed and a finish needs its
crossing before k. Timeout is a truncation (``extras["time_outs"]``), the others are terminal.
"""

from __future__ import annotations

import enum

import torch
from torch import Tensor


class Termination(enum.IntEnum):
    """How an env's episode ended in a step: the one termination enum of the project.

    The lower-case member name is the log key ``Episode_Termination/<name>``; the evaluation
    writes its own label per member (``dronerace.evaluate.metrics.OUTCOME_NAMES``).
    """

    RUNNING = -1
    """The episode goes on."""
    FINISH = 0
    """The last tracked waypoint was passed (before any crash substep)."""
    COLLISION = 1
    """Contact of the drone box with an obstacle, a gate or the ground (or a non-finite pose)."""
    TIMEOUT = 2
    """The time limit was reached: a truncation, not a terminal state."""
    OUT_OF_BOUNDS = 3
    """Left the world box (virtual walls), checked at every substep."""
    INVALID_ACTION = 4
    """The action had a NaN or inf entry (that env is ended, the others are untouched)."""


ENDINGS = tuple(t for t in Termination if t is not Termination.RUNNING)
"""Every way an episode ends, in code order."""


def is_crash(code: Tensor) -> Tensor:
    """The crash events that earn the collision reward. code: (N,) long Termination. Returns (N,) bool."""
    return (code == Termination.COLLISION) | (code == Termination.OUT_OF_BOUNDS)


def first_substep(flags: Tensor) -> Tensor:
    """Index of the first True along the substeps, S where none. flags: (N, S) bool. Returns (N,) long."""
    num = flags.shape[1]
    steps = torch.arange(num, device=flags.device).expand_as(flags)
    return torch.where(flags, steps, num).amin(dim=1)


def valid_segments(crash_substep: Tensor, num_substeps: int) -> Tensor:
    """Segments flown before the crash. crash_substep: (N,) long (S = none). Returns (N, S) bool."""
    return torch.arange(num_substeps, device=crash_substep.device) < crash_substep.unsqueeze(1)


def resolve(collision_substep: Tensor, oob_substep: Tensor, invalid_action: Tensor, finished: Tensor,
            episode_steps: Tensor, max_steps: int, num_substeps: int) -> Tensor:
    """Combine the events of one step into one exclusive termination reason per env.

    Args:
        collision_substep: (N,) long, first substep in contact, S = none.
        oob_substep: (N,) long, first substep outside the bounds, S = none.
        invalid_action: (N,) bool.
        finished: (N,) bool, the last tracked waypoint was passed before any crash substep.
        episode_steps: (N,) long, steps taken in this episode including this one.
        max_steps: episode length in steps.
        num_substeps: S.

    Returns:
        (N,) long :class:`Termination` codes (``RUNNING`` where the episode goes on).
    """
    # A finish counts only when its crossing came before the crash (crossings after it are masked).
    code = torch.full_like(episode_steps, int(Termination.RUNNING))
    code = torch.where(episode_steps >= max_steps, int(Termination.TIMEOUT), code)
    code = torch.where(oob_substep < num_substeps, int(Termination.OUT_OF_BOUNDS), code)
    contact = (collision_substep < num_substeps) & (collision_substep <= oob_substep)
    code = torch.where(contact, int(Termination.COLLISION), code)
    code = torch.where(finished, int(Termination.FINISH), code)
    return torch.where(invalid_action, int(Termination.INVALID_ACTION), code)
