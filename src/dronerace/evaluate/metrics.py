"""Per-episode metrics of recorded trajectories: the paper's §IV-B quantities, per physics substep.

Every metric is a reduction over the physics substeps of one episode. Samples of many episodes
are kept flat, ``(M,)`` with an episode id each, so one ``scatter_reduce`` computes a metric for
every episode at once (episodes have different lengths; nothing is padded).

As in the original, the last env step of a crashed episode is dropped from the speed, angular
speed and motor command metrics (its substeps run past the contact). The safety margin keeps
every substep up to the crash substep (``StepInfo.end_substep``), so a crash shows as a margin
near or below zero, without the poses flown through the obstacle after the contact.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from dronerace.env.terminations import Termination
from dronerace.world.scene import Tag

OUTCOME_NAMES = {Termination.FINISH: "finished", Termination.COLLISION: "crashed", Termination.TIMEOUT: "timeout",
                 Termination.OUT_OF_BOUNDS: "out_of_bounds", Termination.INVALID_ACTION: "invalid_action"}
"""The evaluation's name of each :class:`~dronerace.env.terminations.Termination` of an episode
(``episodes.csv``, ``summary.json``, the report, replays), in report order."""

CRASH_NONE = 0
CRASH_GROUND = 1
CRASH_WITH_NAMES = ("none", "ground") + tuple(t.name.lower() for t in Tag)
"""Name of each crash code: 0 none, 1 ground, ``2 + Tag`` a scene primitive of that tag."""

EPISODE_METRICS = ("safety_margin", "safety_margin_body", "motor_cmd_mean", "motor_cmd_max",
                   "speed_mean", "speed_max", "ang_speed_mean", "ang_speed_max")
"""Names of the metrics :func:`episode_metrics` returns, in report order."""


def crash_code_of_tag(tag: Tensor) -> Tensor:
    """Crash code of scene primitive tags. tag: (...) long, a :class:`Tag`. Returns (...) long."""
    return tag + 2


@dataclass
class SampleTable:
    """Physics substeps of many episodes, flattened to M samples."""

    episode: Tensor
    """(M,) long: the episode each sample belongs to, in [0, E)."""
    last_step: Tensor
    """(M,) bool: the sample lies in the final env step of its episode."""
    speed: Tensor
    """(M,) m/s: norm of the world-frame linear velocity."""
    ang_speed: Tensor
    """(M,) rad/s: norm of the body rates."""
    motor_cmd: Tensor
    """(M,) in [0, 1]: average of the four motor commands."""
    clearance: Tensor
    """(M,) m: signed distance of the body centre to the nearest obstacle, gate or the ground
    (negative inside); the recorder stores the minimum over each env step's substeps."""
    clearance_body: Tensor
    """(M,) m: the same for the body collision box (<= 0 in contact)."""


def segment_reduce(values: Tensor, segment: Tensor, num_segments: int, reduce: str) -> Tensor:
    """Reduce ``values`` per segment; an empty segment gives NaN.

    Args:
        values: (M,) float.
        segment: (M,) long in [0, num_segments).
        reduce: ``"mean"``, ``"amax"`` or ``"amin"``.

    Returns:
        (num_segments,) float.
    """
    out = torch.full((num_segments,), float("nan"), dtype=values.dtype, device=values.device)
    out = out.scatter_reduce(0, segment, values, reduce=reduce, include_self=False)
    count = torch.zeros(num_segments, dtype=torch.long, device=values.device)
    count = count.scatter_add(0, segment, torch.ones_like(segment))
    return out.masked_fill(count == 0, float("nan"))


def episode_metrics(samples: SampleTable, crashed: Tensor) -> dict[str, Tensor]:
    """The paper's trajectory metrics of every episode.

    Args:
        samples: the substeps of E episodes.
        crashed: (E,) bool: episodes that ended in a crash (out of bounds is not a crash here:
            the drone is still flying when it crosses a virtual wall).

    Returns:
        One (E,) tensor per name in :data:`EPISODE_METRICS`: ``safety_margin`` (m, centre),
        ``safety_margin_body`` (m, collision box), ``motor_cmd_mean``/``_max`` (average of the 4
        motor commands, [0, 1]), ``speed_mean``/``_max`` (m/s), ``ang_speed_mean``/``_max``
        (rad/s). An episode without any kept sample gets NaN.
    """
    num = crashed.shape[0]
    ep = samples.episode
    keep = ~(samples.last_step & crashed[ep])
    kept_ep = ep[keep]
    out = {
        "safety_margin": segment_reduce(samples.clearance, ep, num, "amin"),
        "safety_margin_body": segment_reduce(samples.clearance_body, ep, num, "amin"),
    }
    for name, values in (("motor_cmd", samples.motor_cmd), ("speed", samples.speed),
                         ("ang_speed", samples.ang_speed)):
        kept = values[keep]
        out[f"{name}_mean"] = segment_reduce(kept, kept_ep, num, "mean")
        out[f"{name}_max"] = segment_reduce(kept, kept_ep, num, "amax")
    return {name: out[name] for name in EPISODE_METRICS}
