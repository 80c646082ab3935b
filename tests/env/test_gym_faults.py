"""Bad seeds, bad actions and oversized batches through the Gymnasium adapters are clear errors
(issue "Hostile inputs and faults, second round": raw ValueError / NotImplementedError before)."""

import numpy as np
import pytest
import torch

from dronerace.env.config import load_env_cfg
from dronerace.env.gym_adapter import RacingGymEnv
from dronerace.env.gym_vector import RacingVectorEnv
from dronerace.errors import DroneraceError


@pytest.fixture(scope="module")
def env():
    e = RacingGymEnv(load_env_cfg("state"))
    e.reset(seed=0)
    yield e
    e.close()


@pytest.mark.parametrize(("seed", "message"), [
    (2**64, "seed 18446744073709551616 is out of range [0, 2^62]"),  # issue: ValueError from torch
    (2**62 + 1, "is out of range [0, 2^62]"),
    (-1, "seed -1 is out of range"),
    (1.5, "seed must be an int or None, got float 1.5"),
    ("7", "seed must be an int or None, got str '7'"),
    (True, "seed must be an int or None, got bool"),
])
def test_bad_seeds_are_clear_errors(env, seed, message: str) -> None:
    with pytest.raises(DroneraceError) as err:
        env.reset(seed=seed)
    assert message in str(err.value) and str(err.value).startswith("RacingGymEnv.reset: ")
    env.reset(seed=2**62)  # the largest seed works
    envs = RacingVectorEnv(load_env_cfg("state"), 2)
    with pytest.raises(DroneraceError, match=r"RacingVectorEnv.reset: seed"):
        envs.reset(seed=seed)
    envs.close()


@pytest.mark.parametrize(("action", "message"), [
    ("abcd", "got text"),  # issue: ValueError: could not convert string to float
    (["0.1", "0", "0", "0"], "got text"),
    ([0.0, 0.0, 0.0, "x"], "got text"),
    (torch.zeros(4).to_sparse(), "got a sparse Tensor"),  # issue: NotImplementedError / TypeError
    (torch.zeros(1, 4).to_sparse_csr(), "got a sparse Tensor"),
    ({"a": 1}, "got Python objects"),
    (None, "got Python objects"),
    (np.zeros(4, complex), "got complex numbers"),
    (np.zeros(4, bool), "got booleans"),
])
def test_bad_actions_are_clear_errors(env, action, message: str) -> None:
    with pytest.raises(DroneraceError) as err:
        env.step(action)
    assert message in str(err.value) and str(err.value).startswith("RacingGymEnv.step: action must be")


def test_a_vector_env_too_large_for_the_machine_is_refused_before_allocating(monkeypatch) -> None:
    """Issue: num_envs at its allowed maximum (1,048,576) ended in an allocation traceback."""
    from dronerace.env import memory

    monkeypatch.setattr(memory, "machine_memory", lambda: 8 * 2**30)
    with pytest.raises(DroneraceError, match=r"RacingVectorEnv of 1048576 envs needs about \d+\.\d GiB of memory, "
                                             r"more than the limit of 6.0 GiB \(75% of this machine's 8.0 GiB"):
        RacingVectorEnv(load_env_cfg("depth"), 1 << 20)
    RacingVectorEnv(load_env_cfg("depth"), 4).close()  # a small batch is fine
