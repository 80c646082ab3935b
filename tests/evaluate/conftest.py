"""Synthetic episode tables shared by the report and summary tests."""

from pathlib import Path

import pytest
import torch

from dronerace.env.terminations import Termination
from dronerace.evaluate.metrics import CRASH_GROUND, CRASH_NONE, EPISODE_METRICS
from dronerace.evaluate.recording import EpisodeTable


def _make_table(terminations: list[Termination], steps: list[int]) -> EpisodeTable:
    """An episode table of one env per episode; crashes hit the ground."""
    term = torch.tensor([int(t) for t in terminations])
    n = len(terminations)
    return EpisodeTable(
        env=torch.arange(n), index=torch.zeros(n, dtype=torch.long), termination=term,
        crash_with=torch.where(term == Termination.COLLISION, CRASH_GROUND, CRASH_NONE),
        crash_prim=torch.full((n,), -1),
        gates_passed=torch.full((n,), 3), steps=torch.tensor(steps))


def _make_metrics(n: int, speed_max: float = 10.0) -> dict[str, torch.Tensor]:
    """Per-episode metrics: every metric 1.0 except ``speed_max`` = speed_max + episode index."""
    out = {k: torch.ones(n) for k in EPISODE_METRICS}
    out["speed_max"] = speed_max + torch.arange(n, dtype=torch.float32)
    return out


@pytest.fixture(autouse=True, scope="session")
def _one_thread():
    """Tiny tensors run fastest on one thread; a second one only spins on a shared 2-core machine."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture
def make_table():
    return _make_table


@pytest.fixture
def make_metrics():
    return _make_metrics


# two gates 5 m apart after the start, and one box beside the path: a few seconds of flight
TINY_TRACK = """
name: tiny
suite: [obstacles]
waypoints:
  - {position: [0, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: false}
  - {position: [5, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: true}
  - {position: [10, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: true}
obstacles:
  - {shape: box, position: [5, 4, 1.5], size: [1, 1, 1]}
"""


@pytest.fixture(scope="module")
def tiny_track(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("track") / "tiny.yaml"
    path.write_text(TINY_TRACK)
    return path
