"""Training curves of a training run directory: TensorBoard event files or a CSV log."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from dronerace.errors import DroneraceError

Scalars = dict[str, tuple[np.ndarray, np.ndarray]]
"""Tag -> (iterations (K,), values (K,))."""

CURVES = (
    ("Train/mean_episode_length", "episode length [steps]"),
    ("Train/mean_reward", "total reward"),
    ("collision", "collision reward"),
    ("waypoint", "waypoint reward"),
)
"""The paper's training-log panels: a full tag, or the last part of a per-term reward tag."""


def read_scalars(run_dir: Path) -> Scalars:
    """Every scalar series of a training run, from its TensorBoard event files or its CSV log.

    Event files (``events.out.tfevents.*``, searched recursively) win over CSV files; a CSV
    log has a header row whose first column is the iteration and one column per tag.

    Raises:
        DroneraceError: ``run_dir`` is missing or holds no event file and no CSV log.
    """
    if not run_dir.is_dir():
        raise DroneraceError(f"training run directory {run_dir} not found")
    events = sorted(run_dir.rglob("events.out.tfevents.*"))
    if events:
        return _read_events(sorted({p.parent for p in events}))
    logs = sorted(run_dir.rglob("*.csv"))
    if logs:
        return _read_csv(logs[0])
    raise DroneraceError(f"{run_dir}: no TensorBoard event file and no CSV training log")


def find_curve(scalars: Scalars, key: str) -> tuple[str, np.ndarray, np.ndarray] | None:
    """The series named ``key``, else the shortest tag ending in ``/key``; None if absent."""
    if key in scalars:
        return (key, *scalars[key])
    tags = sorted((t for t in scalars if t.rsplit("/", 1)[-1] == key), key=len)
    return (tags[0], *scalars[tags[0]]) if tags else None


def _read_events(dirs: list[Path]) -> Scalars:
    from tensorboard.backend.event_processing import event_accumulator

    out: Scalars = {}
    for d in dirs:
        acc = event_accumulator.EventAccumulator(str(d), size_guidance={event_accumulator.SCALARS: 0})
        acc.Reload()
        for tag in acc.Tags()["scalars"]:
            ev = acc.Scalars(tag)
            out[tag] = (np.array([e.step for e in ev]), np.array([e.value for e in ev]))
    return out


def _read_csv(path: Path) -> Scalars:
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2 or len(rows[0]) < 2:
        raise DroneraceError(f"{path}: a training log needs a header and at least one row")
    header, body = rows[0], rows[1:]
    try:
        table = np.array([[float(x) if x != "" else np.nan for x in r] for r in body])
    except ValueError as exc:
        raise DroneraceError(f"{path}: not a numeric training log ({exc})") from None
    return {tag: (table[:, 0], table[:, i]) for i, tag in enumerate(header) if i > 0}
