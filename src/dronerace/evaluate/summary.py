"""Per-episode rows of a case, the case summaries of ``summary.json``, and ``episodes.csv``."""

from __future__ import annotations

import csv
import io
import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from dronerace.atomic import write_atomic
from dronerace.env.terminations import Termination
from dronerace.evaluate.metrics import CRASH_GROUND, CRASH_NONE, CRASH_WITH_NAMES, EPISODE_METRICS, OUTCOME_NAMES
from dronerace.evaluate.recording import EpisodeTable
from dronerace.evaluate.stats import clustered_interval, describe, wilson_interval

Rows = dict[str, np.ndarray]
"""Column name -> (E,) values: the episodes of one case."""

CASE_COLUMNS = ("suite", "case", "level", "track", "obstacles", "mirror", "seed")
EPISODE_COLUMNS = (CASE_COLUMNS + ("env", "episode", "termination", "crash_with", "crash_part", "gates_passed",
                                   "steps", "time_s", "lap_time") + EPISODE_METRICS)
DISTRIBUTIONS = ("lap_time", "gates_passed") + EPISODE_METRICS
"""Columns whose distribution :func:`summarize_case` reports."""


def episode_rows(case: dict, table: EpisodeTable, metrics: dict[str, Tensor], step_dt: float,
                 part_labels: Sequence[str] | None = None) -> Rows:
    """The episodes of one case as columns (see :data:`EPISODE_COLUMNS`).

    Args:
        case: the case's ``suite, case, level, track, obstacles, mirror, seed`` values.
        table: the episode outcomes.
        metrics: (E,) per-episode metrics of :func:`~dronerace.evaluate.metrics.episode_metrics`.
        step_dt: s, one env (policy) step.
        part_labels: on a track file, what each scene slot belongs to (``TrackSpec.part_labels``):
            ``crash_part`` names the gate or obstacle a crash hit, or ``ground``; None (random
            tracks, whose slots name nothing a reader can find): ``crash_part`` is empty.
    """
    num = table.env.shape[0]
    time_s = table.steps.double() * step_dt
    finished = table.termination == Termination.FINISH
    rows: Rows = {k: np.full(num, case[k], dtype=object) for k in CASE_COLUMNS}
    rows.update(
        env=table.env.numpy(), episode=table.index.numpy(),
        termination=np.array([OUTCOME_NAMES[Termination(int(t))] for t in table.termination], dtype=object),
        crash_with=np.array([CRASH_WITH_NAMES[int(c)] for c in table.crash_with], dtype=object),
        crash_part=np.array([_part(int(c), int(p), part_labels) for c, p in zip(table.crash_with, table.crash_prim)],
                            dtype=object),
        gates_passed=table.gates_passed.numpy(), steps=table.steps.numpy(), time_s=time_s.numpy(),
        lap_time=torch.where(finished, time_s, torch.nan).numpy())
    rows.update({k: v.double().numpy() for k, v in metrics.items()})
    return rows


def summarize_case(rows: Rows, case: dict) -> dict:
    """Success rate with its 95 % interval (clustered by track on random tracks, whose episodes
    share one; :func:`clustered_interval`), termination and crash counts, distributions."""
    term = rows["termination"]
    finished = term == "finished"
    if case.get("level") is None:  # one track for all envs, one independent spawn per episode
        success = wilson_interval(int(finished.sum()), len(term))
    else:
        tracks = rows["env"]
        ids = sorted(set(tracks.tolist()))
        success = clustered_interval([int(finished[tracks == i].sum()) for i in ids],
                                     [int((tracks == i).sum()) for i in ids])
    return {
        **case,
        "episodes": len(term),
        "tracks": len(set(rows["env"].tolist())),
        "success": success.as_dict(),
        "terminations": {name: int((term == name).sum()) for name in OUTCOME_NAMES.values()},
        "crash_with": {c: int((rows["crash_with"] == c).sum()) for c in CRASH_WITH_NAMES[1:]},
        "crash_part": dict(Counter(p for p in rows["crash_part"].tolist() if p).most_common()),
        "top_speed_kmh": _finite_max(rows["speed_max"]) * 3.6,
        **{k: describe(torch.as_tensor(rows[k].astype(float))) for k in DISTRIBUTIONS},
    }


def summarize_pool(name: str, cases: Sequence[dict]) -> dict:
    """Pooled success rate of several cases (e.g. all hard tracks), each case one cluster."""
    success = clustered_interval([c["success"]["successes"] for c in cases], [c["success"]["trials"] for c in cases])
    return {"name": name, "cases": [c["case"] for c in cases], "success": success.as_dict(),
            "top_speed_kmh": max((c["top_speed_kmh"] for c in cases), default=math.nan)}


def write_episodes_csv(path: Path, all_rows: Sequence[Rows]) -> Path:
    """One CSV line per episode of every case, columns :data:`EPISODE_COLUMNS` (written atomically)."""
    text = io.StringIO(newline="")
    w = csv.writer(text)
    w.writerow(EPISODE_COLUMNS)
    for rows in all_rows:
        for i in range(len(rows["env"])):
            w.writerow([_cell(rows[c][i]) for c in EPISODE_COLUMNS])
    return write_atomic(path, text.getvalue())


def _part(crash_with: int, prim: int, labels: Sequence[str] | None) -> str:
    """The ``crash_part`` of one episode (see :func:`episode_rows`)."""
    if labels is None or crash_with == CRASH_NONE:
        return ""
    return "ground" if crash_with == CRASH_GROUND else labels[prim]


def _finite_max(v: np.ndarray) -> float:
    v = v.astype(float)
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else math.nan


def _cell(x: object) -> object:
    if x is None:
        return ""
    if isinstance(x, (float, np.floating)):
        return "" if not math.isfinite(x) else f"{float(x):.6g}"
    return x
