"""torchrun on CPU (gloo): ranks stay in sync, really average their gradients, count their episodes
together, and resume each rank's own generators."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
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
    plain_summary = runner._EpisodeTracker.summary

    def summary(self):  # keep this rank's own episode count next to the summed one
        local = float(self.finished[0])
        return plain_summary(self) | {{"local_episodes": local}}

    def iterate(self):  # record every rank's weights and episode stats after each update
        stats = plain(self)
        state = {{"actor": self.alg.actor.state_dict(), "norm": self.alg.value_normalizer.state_dict(),
                  "episodes": torch.tensor([stats.episodes["Train/episodes"], stats.episodes["local_episodes"]])}}
        torch.save(state, f"{{sys.argv[1]}}_rank{{os.getenv('RANK', '0')}}_it{{self.current_learning_iteration}}.pt")
        return stats

    runner.RandomizingRunner.iterate = iterate
    runner._EpisodeTracker.summary = summary
    resume = sys.argv[2] == "resume" if len(sys.argv) > 2 else False
    overrides = {overrides!r}
    if resume:
        train("state", [o for o in overrides if o.startswith("run.")], resume=sys.argv[1],
              env_factory=fake_factory())
    else:
        train("state", overrides, run_dir=sys.argv[1], env_factory=fake_factory())
""")

_ENV = {"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"}


def _torchrun(script: Path, *args: str, ranks: int = 2) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={ranks}",
                           str(script), *args], capture_output=True, text=True, timeout=240, env=_ENV)


def _script(tmp_path: Path, tiny: list[str], iterations: int, extra: tuple[str, ...] = ()) -> Path:
    script = tmp_path / f"run{iterations}.py"
    script.write_text(_SCRIPT.format(here=str(HERE), overrides=tiny + [f"run.iterations={iterations}",
                                                                      "run.save_interval=1", *extra]))
    return script


def _states(run: Path, rank: int, iterations: int) -> list[dict]:
    return [torch.load(f"{run}_rank{rank}_it{i}.pt", weights_only=True) for i in range(1, iterations + 1)]


def _same(a: dict, b: dict) -> bool:
    return all(torch.equal(a[part][k], b[part][k]) for part in ("actor", "norm") for k in a[part])


def test_two_cpu_ranks_stay_identical_and_differ_from_one(tmp_path: Path, tiny: list[str]) -> None:
    # 48 steps per rollout: every env's 40-step episode ends at least once
    script = _script(tmp_path, tiny, 2, ("ppo.num_steps_per_env=48",))
    two = _torchrun(script, str(tmp_path / "two"))
    assert two.returncode == 0, two.stderr[-3000:]
    one = subprocess.run([sys.executable, str(script), str(tmp_path / "one")], capture_output=True, text=True,
                         timeout=120, env=_ENV)
    assert one.returncode == 0, one.stderr[-3000:]

    rank0, rank1 = _states(tmp_path / "two", 0, 2), _states(tmp_path / "two", 1, 2)
    assert all(_same(a, b) for a, b in zip(rank0, rank1)), "ranks diverged"
    # the single process is rank 0 alone (same seeds, same env): any difference is rank 1's data
    alone = _states(tmp_path / "one", 0, 1)[0]
    assert not _same(alone, rank0[0])
    # each rank logs the episodes of both ranks' rollouts (the curriculum moves on them)
    for it in (0, 1):
        (total0, own0), (total1, own1) = rank0[it]["episodes"].tolist(), rank1[it]["episodes"].tolist()
        assert own0 >= 4 and own1 >= 4 and total0 == total1 == own0 + own1
    assert alone["episodes"][0] == alone["episodes"][1] == rank0[0]["episodes"][1]
    assert [p.name for p in list_checkpoints(tmp_path / "two")] == ["model_000001.pt", "model_000002.pt"]
    line = json.loads((tmp_path / "two" / "progress.jsonl").read_text().splitlines()[0])
    assert line["Train/episodes"] == rank0[0]["episodes"][0]
    assert line["Perf/samples_per_s"] * (line["Perf/collection_time"] + line["Perf/learning_time"]) == \
        pytest.approx(2 * 4 * 48)


def test_two_rank_resume_continues_each_ranks_generators(tmp_path: Path, tiny: list[str]) -> None:
    straight = _torchrun(_script(tmp_path, tiny, 3), str(tmp_path / "straight"))
    assert straight.returncode == 0, straight.stderr[-3000:]
    first = _torchrun(_script(tmp_path, tiny, 2), str(tmp_path / "cut"))
    assert first.returncode == 0, first.stderr[-3000:]
    saved = torch.load(list_checkpoints(tmp_path / "cut")[-1], weights_only=True)
    assert len(saved["rank_states"]) == 2
    assert not torch.equal(saved["rank_states"][0]["generator_states"]["env"],
                           saved["rank_states"][1]["generator_states"]["env"])
    resumed = _torchrun(_script(tmp_path, tiny, 3), str(tmp_path / "cut"), "resume")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    # bit-identical to the run that was never cut: rank 1 continued its own env, not rank 0's
    for rank in (0, 1):
        assert _same(_states(tmp_path / "straight", rank, 3)[2], _states(tmp_path / "cut", rank, 3)[2])


def test_more_ranks_than_the_checkpoint_had_is_refused(tmp_path: Path, tiny: list[str]) -> None:
    one = subprocess.run([sys.executable, str(_script(tmp_path, tiny, 1)), str(tmp_path / "one")],
                         capture_output=True, text=True, timeout=120, env=_ENV)
    assert one.returncode == 0, one.stderr[-3000:]
    two = _torchrun(_script(tmp_path, tiny, 2), str(tmp_path / "one"), "resume")
    assert two.returncode != 0
    assert "written by 1 process, so 2 processes cannot each continue their own generators" in two.stderr
