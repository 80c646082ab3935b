"""torchrun on CPU (gloo): ranks stay in sync and really average their gradients."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import torch

from dronerace.learn.checkpoint import list_checkpoints

HERE = Path(__file__).parent

_SCRIPT = textwrap.dedent("""
    import os, sys
    import torch
    sys.path.insert(0, {here!r})
    from fake_env import fake_factory
    from dronerace.learn import runner
    from dronerace.learn.train import train

    plain = runner.RandomizingRunner.iterate

    def iterate(self):  # record every rank's weights after each update
        stats = plain(self)
        state = {{"actor": self.alg.actor.state_dict(), "norm": self.alg.value_normalizer.state_dict()}}
        torch.save(state, f"{{sys.argv[1]}}_rank{{os.getenv('RANK', '0')}}_it{{self.current_learning_iteration}}.pt")
        return stats

    runner.RandomizingRunner.iterate = iterate
    train("state", {overrides!r}, run_dir=sys.argv[1], env_factory=fake_factory())
""")


def _states(run: Path, rank: int, iterations: int) -> list[dict]:
    return [torch.load(f"{run}_rank{rank}_it{i}.pt", weights_only=True) for i in range(1, iterations + 1)]


def _same(a: dict, b: dict) -> bool:
    return all(torch.equal(a[part][k], b[part][k]) for part in ("actor", "norm") for k in a[part])


def test_two_cpu_ranks_stay_identical_and_differ_from_one(tmp_path: Path, tiny: list[str]) -> None:
    script = tmp_path / "run.py"
    script.write_text(_SCRIPT.format(here=str(HERE),
                                     overrides=tiny + ["run.iterations=2", "run.save_interval=1"]))
    env = {"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}
    two = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
                          str(script), str(tmp_path / "two")], capture_output=True, text=True, timeout=240, env=env)
    assert two.returncode == 0, two.stderr[-3000:]
    one = subprocess.run([sys.executable, str(script), str(tmp_path / "one")], capture_output=True, text=True,
                         timeout=120, env=env)
    assert one.returncode == 0, one.stderr[-3000:]

    rank0, rank1 = _states(tmp_path / "two", 0, 2), _states(tmp_path / "two", 1, 2)
    assert all(_same(a, b) for a, b in zip(rank0, rank1)), "ranks diverged"
    # the single process is rank 0 alone (same seeds, same env): any difference is rank 1's data
    alone = _states(tmp_path / "one", 0, 1)[0]
    assert not _same(alone, rank0[0])
    assert [p.name for p in list_checkpoints(tmp_path / "two")] == ["model_000001.pt", "model_000002.pt"]
