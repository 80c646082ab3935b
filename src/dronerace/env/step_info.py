"""``StepInfo``: everything one :meth:`RacingEnv.step` knows about what happened, returned once.

``RacingEnv.step`` returns ``(obs, reward, done, extras)`` with ``extras["step"]`` a
:class:`StepInfo`. Its tensors describe the step *before* the reset of the envs that ended in it
(the reset ones start their next episode in the returned observation).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict
from torch import Tensor

from dronerace.env.terminations import Termination, is_crash
from dronerace.sim.state import StepTrace


@dataclass
class StepInfo:
    """One env step of N envs with S physics substeps."""

    trace: StepTrace
    """The physics substeps of the step (every substep, also those after a crash)."""
    termination: Tensor
    """(N,) long :class:`Termination`: how the episode ended in this step, ``RUNNING`` if it goes on."""
    end_substep: Tensor
    """(N,) long in 0..S-1: the substep whose pose the step's rewards were computed at and after
    which the step's path does not count: the crash substep (first substep whose interval holds a
    contact, or first substep out of bounds) on a ``COLLISION`` / ``OUT_OF_BOUNDS`` step, else S-1."""
    contact_prim: Tensor
    """(N,) long: the scene primitive of that contact (an index into the env's scene),
    ``world.collision.GROUND``, or ``world.collision.NO_HIT`` (no contact, or a non-finite pose)."""
    passed: Tensor
    """(N,) long: waypoints passed in this step (only before ``end_substep``, in order)."""
    final_obs: TensorDict | None = None
    """With ``keep_final_obs``: the observations of the envs that ended in this step, before their
    reset, batch [K] in ascending env order (``done.nonzero()``); None when none ended."""

    @property
    def done(self) -> Tensor:
        """(N,) bool: the episode ended in this step."""
        return self.termination != Termination.RUNNING

    @property
    def contact_substep(self) -> Tensor:
        """(N,) long: substep 0..S-1 whose interval (s-1, s] holds the contact that ended the episode,
        -1 unless ``termination`` is ``COLLISION`` (a contact wins only up to the first substep out of
        bounds, so it is then ``end_substep``)."""
        return torch.where(self.termination == Termination.COLLISION, self.end_substep, -1)

    @property
    def crashed(self) -> Tensor:
        """(N,) bool: the episode ended in a collision or out of bounds (the collision reward)."""
        return is_crash(self.termination)

    @property
    def timed_out(self) -> Tensor:
        """(N,) bool: the time limit ended the episode (a truncation)."""
        return self.termination == Termination.TIMEOUT


def hold_after(x: Tensor, end_substep: Tensor) -> Tensor:
    """``x`` with every substep after ``end_substep`` replaced by the one at ``end_substep``.

    A reduction over the substeps of the result (a minimum clearance, say) then covers only the
    path flown up to the end of the step.

    Args:
        x: (*B, S, *F) per-substep values (e.g. (N, S, 3) positions or (N, T, S, 4) attitudes).
        end_substep: (*B,) long in 0..S-1 (:attr:`StepInfo.end_substep`).

    Returns:
        (*B, S, *F), the same dtype and memory layout (strides) as ``x``: float reductions over a
        differently laid out copy may round differently, so a step without a crash gives bit-identical
        results.
    """
    batch = end_substep.dim()
    num_sub = x.shape[batch]
    idx = torch.minimum(torch.arange(num_sub, device=x.device), end_substep.unsqueeze(-1))  # (*B, S)
    idx = idx.view(*idx.shape, *([1] * (x.dim() - batch - 1))).expand_as(x)
    return torch.empty_like(x).copy_(x.gather(batch, idx))
