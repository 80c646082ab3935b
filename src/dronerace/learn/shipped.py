"""The shipped policy and its training chain, package data in ``dronerace/data/policies/``.

The chain (``scripts/train_shipped.sh``) is five PPO stages, each warm-started from the one before
and each run with the train preset of its name (:data:`CHAIN`: ``state`` -> ``depth_structured`` ->
``depth_long_structured`` -> ``depth_union_wide_structured`` -> ``depth_union_wide_structured_dense``),
then one step that is not training: the shipped policy is the weight interpolation of the last two
stages at :data:`ALPHA` (``dronerace interpolate``). Every stage's last checkpoint ships inside the
package with the resolved config of its run beside it (``<stage>.pt``, ``<stage>.config.yaml``), and
the shipped policy as ``shipped.pt``; so do stages 2 and 3 of the previous release's chain
(:data:`PREVIOUS`). They are found through the installed package (:func:`dronerace.cfg.data_path`,
importlib.resources), never through the working directory, so ``--policy shipped:depth_structured``
and a preset's ``policy.warm_start: shipped:state`` work from any directory.

A checkpoint string names a file: ``shipped`` (the shipped policy), ``shipped:STAGE`` (that stage's
checkpoint, :data:`STAGES`), or any other string, a path.
"""

from __future__ import annotations

from pathlib import Path

from dronerace.cfg import data_path, show
from dronerace.errors import DroneraceError

SHIPPED = "shipped"
"""The name of the shipped policy (``--policy shipped``, the default); ``shipped:STAGE`` names a stage."""
CHAIN = ("state", "depth_structured", "depth_long_structured", "depth_union_wide_structured",
         "depth_union_wide_structured_dense")
"""The shipped chain's PPO stages in training order, each named after the train preset it runs."""
ALPHA = 0.5
"""The shipped policy's actor: ``(1 - ALPHA) *`` the fourth stage's ``+ ALPHA *`` the fifth's (chosen on
the validation worlds among 0, 0.25, 0.5, 0.75 and 1; docs/recipes.md)."""
PREVIOUS = ("depth", "depth_long")
"""Stages 2 and 3 of the previous release's chain (``state`` -> ``depth`` -> ``depth_long`` ->
``depth_union_wide``), still packaged: the presets ``depth_long`` and ``depth_union_wide`` warm-start
from them."""
STAGES = CHAIN + PREVIOUS
"""Every packaged stage checkpoint, named ``shipped:STAGE``."""


def shipped_names() -> tuple[str, ...]:
    """The checkpoint strings that name a shipped file: ``shipped`` and ``shipped:STAGE`` per stage."""
    return (SHIPPED, *(f"{SHIPPED}:{stage}" for stage in STAGES))


def shipped_path(stage: str = SHIPPED) -> Path:
    """A packaged checkpoint: the shipped policy (the default, ``dronerace/data/policies/shipped.pt``)
    or a stage's.

    Raises:
        DroneraceError: ``stage`` is neither :data:`SHIPPED` nor one of :data:`STAGES`.
    """
    if stage != SHIPPED and stage not in STAGES:
        raise _unknown(stage)
    return data_path("policies", f"{stage}.pt")


def _unknown(stage: str) -> DroneraceError:
    return DroneraceError(f"unknown stage {show(stage)} of the shipped chain; the shipped checkpoints: "
                          f"{', '.join(shipped_names())}")


def shipped_stage(spec: str) -> str | None:
    """The packaged checkpoint a checkpoint string names (:data:`SHIPPED` or a stage), None for a path.

    Raises:
        DroneraceError: ``spec`` is ``shipped:`` followed by no stage of :data:`STAGES`.
    """
    if spec == SHIPPED:
        return SHIPPED
    head, colon, stage = spec.partition(":")
    if head != SHIPPED or not colon:
        return None
    if stage not in STAGES:
        raise _unknown(stage)
    return stage


def shipped_file(stage: str = SHIPPED) -> Path:
    """:func:`shipped_path`, checked to exist.

    Raises:
        DroneraceError: an unknown stage, or the file is missing from the installed package.
    """
    path = shipped_path(stage)
    if not path.is_file():
        what = "the shipped policy" if stage == SHIPPED else f"the shipped chain's stage {stage!r}"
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
