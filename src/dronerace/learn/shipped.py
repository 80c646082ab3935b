"""The shipped policy and its training chain, package data in ``dronerace/data/policies/``.

The chain (``scripts/train_shipped.sh``) is four PPO stages, each warm-started from the one before
and each run with the train preset of its name: ``state`` -> ``depth`` -> ``depth_long`` ->
``depth_union_wide``. Every stage's last checkpoint ships inside the package, with the resolved
config of its run beside it (``<file>.config.yaml``): ``state.pt``, ``depth.pt``, ``depth_long.pt``
and, for the last stage, ``shipped.pt``, the shipped policy. They are found through the installed
package (:func:`dronerace.cfg.data_path`, importlib.resources), never through the working directory,
so ``--policy shipped:depth`` and a preset's ``policy.warm_start: shipped:depth`` work from any
directory.

A checkpoint string names a file: ``shipped`` (the shipped policy), ``shipped:STAGE`` (that stage's
checkpoint, ``shipped:depth_union_wide`` being ``shipped``), or any other string, a path.
"""

from __future__ import annotations

from pathlib import Path

from dronerace.cfg import data_path, show
from dronerace.errors import DroneraceError

SHIPPED = "shipped"
"""The name of the shipped policy (``--policy shipped``, the default); ``shipped:STAGE`` names a stage."""
STAGES = ("state", "depth", "depth_long", "depth_union_wide")
"""The shipped chain's stages in training order, each named after the train preset it runs."""


def shipped_names() -> tuple[str, ...]:
    """The checkpoint strings that name a shipped file: ``shipped`` and ``shipped:STAGE`` per stage."""
    return (SHIPPED, *(f"{SHIPPED}:{stage}" for stage in STAGES))


def shipped_path(stage: str = STAGES[-1]) -> Path:
    """A stage's checkpoint inside the installed package; the last stage's (the default) is the shipped
    policy, ``dronerace/data/policies/shipped.pt``.

    Raises:
        DroneraceError: ``stage`` is not one of :data:`STAGES`.
    """
    if stage not in STAGES:
        raise DroneraceError(f"unknown stage {show(stage)} of the shipped chain; the shipped checkpoints: "
                             f"{', '.join(shipped_names())}")
    return data_path("policies", f"{SHIPPED if stage == STAGES[-1] else stage}.pt")


def shipped_stage(spec: str) -> str | None:
    """The stage a checkpoint string names (``shipped``: the last one), None for a path.

    Raises:
        DroneraceError: ``spec`` is ``shipped:`` followed by no stage of :data:`STAGES`.
    """
    if spec == SHIPPED:
        return STAGES[-1]
    head, colon, stage = spec.partition(":")
    if head != SHIPPED or not colon:
        return None
    shipped_path(stage)  # refuses an unknown stage, listing the valid names
    return stage


def shipped_file(stage: str = STAGES[-1]) -> Path:
    """:func:`shipped_path`, checked to exist.

    Raises:
        DroneraceError: an unknown stage, or the file is missing from the installed package.
    """
    path = shipped_path(stage)
    if not path.is_file():
        what = "the shipped policy" if stage == STAGES[-1] else f"the shipped chain's stage {stage!r}"
        raise DroneraceError(f"{what} {path} is missing from the installed dronerace package (reinstall it)")
    return path


def shipped_checkpoint(spec: str) -> Path | None:
    """The shipped file (:func:`shipped_file`) a checkpoint string names, ``shipped`` or
    ``shipped:STAGE``; None for any other string. The one resolver of the shipped names, behind
    ``policy.warm_start`` and every command's ``--policy``.

    Raises:
        DroneraceError: an unknown stage (listing the valid names), or a shipped file missing from
            the installed package.
    """
    stage = shipped_stage(spec)
    return None if stage is None else shipped_file(stage)


def checkpoint_file(spec: str) -> Path:
    """The file a checkpoint string names: a shipped one (:func:`shipped_checkpoint`), else the path
    ``spec`` itself (not checked here).

    Raises:
        DroneraceError: an unknown stage, or a shipped file missing from the installed package.
    """
    shipped = shipped_checkpoint(spec)
    return Path(spec) if shipped is None else shipped
