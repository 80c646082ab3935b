"""Shared test fixtures: a seeded generator and the device under test (CPU in CI)."""

from __future__ import annotations

import os

import pytest
import torch

torch.set_num_threads(min(2, os.cpu_count() or 1))


@pytest.fixture
def device() -> torch.device:
    """Device under test: ``cuda`` when DRONERACE_TEST_DEVICE=cuda, else CPU."""
    return torch.device(os.environ.get("DRONERACE_TEST_DEVICE", "cpu"))


@pytest.fixture
def gen() -> torch.Generator:
    """A CPU generator with a fixed seed."""
    return torch.Generator().manual_seed(1234)
