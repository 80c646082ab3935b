"""Which envs a batched world container changed, so that derived caches refresh themselves.

:class:`~dronerace.world.scene.Scene` and :class:`~dronerace.world.waypoints.Waypoints` each own
an :class:`EditLog` that their mutating method (``assign``) writes. A cache (the renderer's packed
primitives, the env's gate corners) keeps the ``version`` it was built at and asks
:meth:`EditLog.changed_since` for the envs to rebuild. All of it is host-side: checking an
unchanged container costs one integer comparison and no device synchronization.
"""

from __future__ import annotations

from collections import deque

import torch
from torch import Tensor

MAX_EDITS = 64
"""Edits remembered; a cache older than that rebuilds every env."""


class EditLog:
    """A version counter and the env ids changed by the last :data:`MAX_EDITS` edits."""

    def __init__(self) -> None:
        self.version = 0
        """Number of edits so far; a cache built at this version is up to date."""
        self._edits: deque[tuple[int, Tensor]] = deque(maxlen=MAX_EDITS)

    def record(self, env_ids: Tensor) -> None:
        """Note an edit of ``env_ids`` ((K,) integer indices or an (N,) bool mask)."""
        ids = env_ids.nonzero().squeeze(-1) if env_ids.dtype == torch.bool else env_ids.long().clone()
        self.version += 1
        self._edits.append((self.version, ids.reshape(-1)))

    def changed_since(self, version: int) -> Tensor | None:
        """(K,) long: the distinct envs edited after ``version`` (empty if none); None when the log no
        longer reaches back that far (rebuild every env)."""
        if version >= self.version:
            return torch.zeros(0, dtype=torch.long)
        if not self._edits or self._edits[0][0] > version + 1:
            return None
        ids = [e for v, e in self._edits if v > version]
        return torch.cat([e.to(ids[0].device) for e in ids]).unique()
