"""Tiny training settings shared by the learning tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
import torch

TINY = ["num_envs=4", "ppo.num_steps_per_env=8", "ppo.minibatch_size=16", "ppo.num_learning_epochs=2",
        "run.progress_bar=false", "env.sim.compile=false"]
"""Overrides that make one PPO iteration take milliseconds on the toy env (and skip the presets'
torch.compile of the simulator, a minute or two per process on a cold cache)."""


@pytest.fixture
def tiny() -> list[str]:
    return list(TINY)


@pytest.fixture(autouse=True)
def _one_thread() -> Iterator[None]:
    """Tiny tensors run fastest on one thread; a second thread only spins on a shared 2-core machine."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
