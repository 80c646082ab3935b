"""Obstacle-density curriculum: the clutter of the training worlds follows the policy's success.

Each env's obstacle counts are thinned by u ~ U(lo, hi) (``world.obstacles.density_scale``). The
curriculum owns ``hi``: it starts at ``curriculum.start`` and, after every iteration, rises by
``step`` when the success of the rollout (``Train/first_episode_finish``: the share of envs whose
first episode on their new track finished) is at least ``up``, falls by ``step`` below ``down``,
and stays within [lo, the preset's hi]. As in Aerial Gym's navigation task (obstacle count +2
above 70 % success, -1 below 60 %), but continuous. (The share of finished episodes among all
that ended is no measure of it: an env that crashes at every respawn adds dozens of crashes.)
"""

from __future__ import annotations

from dataclasses import dataclass

from dronerace.cfg import Validated, bounded
from dronerace.errors import ConfigError


@dataclass
class CurriculumCfg(Validated):
    """The density curriculum (off by default: the paper has none)."""

    enabled: bool = False
    """Adapt the upper bound of ``env.world.obstacles.density_scale`` to the training success."""
    start: float = bounded(0.2, 0.0, 10.0)
    """Initial upper bound of the density scale (clamped to the preset's range)."""
    step: float = bounded(0.05, 1e-4, 10.0)
    """Change of the bound per iteration."""
    up: float = bounded(0.6, 0.0, 1.0)
    """Rollout success (first episodes finished) at or above which the bound rises."""
    down: float = bounded(0.4, 0.0, 1.0)
    """Rollout success below which the bound falls (at most ``up``)."""

    def check(self, source: str, prefix: str) -> None:
        if self.down > self.up:
            raise ConfigError(f"{source}: {prefix}down: {self.down:g} is above up {self.up:g}")


class DensityCurriculum:
    """The current upper bound of the density scale and its update rule."""

    def __init__(self, cfg: CurriculumCfg, density_scale: tuple[float, float]) -> None:
        """Args:
            cfg: the rule.
            density_scale: the preset's (lo, hi): the bound moves within [lo, hi].
        """
        self.cfg = cfg
        self.lo, self.ceiling = density_scale
        self.level = min(max(cfg.start, self.lo), self.ceiling)

    @property
    def density_scale(self) -> tuple[float, float]:
        """(lo, current bound) for the next worlds."""
        return self.lo, self.level

    def update(self, finish_share: float | None) -> float:
        """Move the bound after an iteration by its success; ``None`` (no episode ended) leaves it. Returns the bound."""
        if finish_share is not None:
            if finish_share >= self.cfg.up:
                self.level = min(self.level + self.cfg.step, self.ceiling)
            elif finish_share < self.cfg.down:
                self.level = max(self.level - self.cfg.step, self.lo)
        return self.level
