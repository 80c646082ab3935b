"""``dronerace train``: a new run from a preset, or a run resumed in its own directory."""

from __future__ import annotations

from pathlib import Path

from dronerace.cfg import clip
from dronerace.errors import DroneraceError
from dronerace.learn.train import train

DEFAULT_CONFIG = "cpu"
"""The preset of a new run when no ``--config`` is given."""


def train_policy(config: str | None, overrides: list[str], resume: Path | None, run_dir: Path | None,
                 device: str, seed: int | None) -> Path:
    """Run :func:`dronerace.learn.train.train` with the command's arguments; returns the run directory.

    Args:
        config: ``--config``, a preset name or YAML file; None = :data:`DEFAULT_CONFIG`.
        overrides: ``key.sub=value`` items.
        resume: ``--resume RUN_DIR``; refused with ``config`` or ``run_dir`` (a resumed run keeps
            its directory and its saved config).
        run_dir: ``--run-dir`` of a new run.
        device: torch device.
        seed: ``--seed`` of a new run.

    Raises:
        DroneraceError: ``--config`` or ``--run-dir`` with ``--resume``, and every refusal of ``train``
            (the messages cut a long path).
    """
    if resume is not None:
        given = [flag for flag, value in (("--config", config), ("--run-dir", run_dir)) if value is not None]
        if given:
            raise DroneraceError(
                f"{' and '.join(given)} cannot be given with --resume: a resumed run keeps its own directory and "
                f"its saved config ({clip(str(resume / 'config.yaml'))}; only run.* overrides apply); to start a new "
                "run from its checkpoint, leave out --resume and give policy.warm_start=CHECKPOINT")
    return train(config=config or DEFAULT_CONFIG, overrides=overrides, resume=resume, run_dir=run_dir,
                 device=device, seed=seed)
