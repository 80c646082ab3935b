"""Shared test fixtures: a seeded generator and the device under test (CPU in CI)."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator

import pytest
import torch

torch.set_num_threads(min(2, os.cpu_count() or 1))


@pytest.fixture(autouse=True)
def _signal_handlers_kept(request: pytest.FixtureRequest) -> Iterator[None]:
    """A test (or the code it runs in-process: train, the commands) that leaves the SIGINT or SIGTERM
    handler changed fails, and the handler is put back for the tests after it. (A suite started in the
    background with ``&`` inherits an ignored SIGINT: a test that sends a Ctrl-C sets its own handler.)"""
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    yield
    left = {sig: signal.getsignal(sig) for sig in before}
    changed = [f"{signal.Signals(sig).name} handler {left[sig]!r} (was {before[sig]!r})"
               for sig in before if left[sig] != before[sig]]
    for sig, handler in before.items():
        if handler is not None:
            signal.signal(sig, handler)
    if changed:
        pytest.fail(f"{request.node.nodeid} left the {'; '.join(changed)}", pytrace=False)


@pytest.fixture
def device() -> torch.device:
    """Device under test: ``cuda`` when DRONERACE_TEST_DEVICE=cuda, else CPU."""
    return torch.device(os.environ.get("DRONERACE_TEST_DEVICE", "cpu"))


@pytest.fixture
def gen() -> torch.Generator:
    """A CPU generator with a fixed seed."""
    return torch.Generator().manual_seed(1234)


@pytest.fixture
def long_path() -> str:
    """3000 characters of folders that do not exist, under Linux's 4096-byte PATH_MAX (the system says
    the folder is missing, not that the name is too long): an output path an error message must cut."""
    return "abcdefghi/" * 300


BLOCKED_TRACK = """
name: blocked
waypoints:
  - {position: [0, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: false}
  - {position: [6, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: true}
  - {position: [12, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: true}
obstacles:
  - {shape: box, position: [3, 0, 1.5], size: [0.2, 4, 4]}
"""


@pytest.fixture
def blocked_track(tmp_path):
    """A track file whose one obstacle, a wall, stands across the straight line to gate 1."""
    path = tmp_path / "blocked.yaml"
    path.write_text(BLOCKED_TRACK)
    return path
