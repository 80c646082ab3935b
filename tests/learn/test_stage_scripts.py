"""scripts/stages.sh, the pipeline scripts' stage runner: how RANKS splits a preset over processes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _split(config: str, ranks: str | None) -> subprocess.CompletedProcess:
    env = {"PATH": "/usr/bin:/bin", "PYTHON": sys.executable} | ({"RANKS": ranks} if ranks else {})
    return subprocess.run(["bash", "-c", f". scripts/stages.sh; split {config}"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)


def test_two_ranks_halve_the_envs_and_the_minibatch() -> None:
    out = _split("depth", "2")  # depth: 512 envs, minibatches of 16384
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["num_envs=256", "ppo.minibatch_size=8192"]


def test_one_rank_adds_nothing() -> None:
    for ranks in (None, "1"):
        out = _split("depth", ranks)
        assert out.returncode == 0 and out.stdout == ""


def test_ranks_that_do_not_divide_the_preset_are_refused() -> None:
    out = _split("depth", "3")
    assert out.returncode != 0
    assert "RANKS=3: depth's num_envs 512 and ppo.minibatch_size 16384 must both divide by it" in out.stderr
