"""torchrun on CPU (gloo): ranks stay in sync, really average their gradients, count their episodes
together, and resume each rank's own generators."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from ranks import alone, same, script, states, torchrun

from dronerace.learn.checkpoint import list_checkpoints


def test_two_cpu_ranks_stay_identical_and_differ_from_one(tmp_path: Path, tiny: list[str]) -> None:
    # 48 steps per rollout: every env's 40-step episode ends at least once
    run = script(tmp_path, tiny, 2, ("ppo.num_steps_per_env=48",))
    two = torchrun(run, str(tmp_path / "two"))
    assert two.returncode == 0, two.stderr[-3000:]
    one = alone(run, str(tmp_path / "one"))
    assert one.returncode == 0, one.stderr[-3000:]

    rank0, rank1 = states(tmp_path / "two", 0, 2), states(tmp_path / "two", 1, 2)
    assert all(same(a, b) for a, b in zip(rank0, rank1)), "ranks diverged"
    # the single process is rank 0 alone (same seeds, same env): any difference is rank 1's data
    single = states(tmp_path / "one", 0, 1)[0]
    assert not same(single, rank0[0])
    # each rank logs the episodes of both ranks' rollouts (the curriculum moves on them)
    for it in (0, 1):
        (total0, own0), (total1, own1) = rank0[it]["episodes"].tolist(), rank1[it]["episodes"].tolist()
        assert own0 >= 4 and own1 >= 4 and total0 == total1 == own0 + own1
    assert single["episodes"][0] == single["episodes"][1] == rank0[0]["episodes"][1]
    assert [p.name for p in list_checkpoints(tmp_path / "two")] == ["model_000001.pt", "model_000002.pt"]
    line = json.loads((tmp_path / "two" / "progress.jsonl").read_text().splitlines()[0])
    assert line["Train/episodes"] == rank0[0]["episodes"][0]
    assert line["Perf/samples_per_s"] * (line["Perf/collection_time"] + line["Perf/learning_time"]) == \
        pytest.approx(2 * 4 * 48)


def test_two_rank_resume_continues_each_ranks_generators(tmp_path: Path, tiny: list[str]) -> None:
    straight = torchrun(script(tmp_path, tiny, 3), str(tmp_path / "straight"))
    assert straight.returncode == 0, straight.stderr[-3000:]
    first = torchrun(script(tmp_path, tiny, 2), str(tmp_path / "cut"))
    assert first.returncode == 0, first.stderr[-3000:]
    saved = torch.load(list_checkpoints(tmp_path / "cut")[-1], weights_only=True)
    assert len(saved["rank_states"]) == 2
    assert not torch.equal(saved["rank_states"][0]["generator_states"]["env"],
                           saved["rank_states"][1]["generator_states"]["env"])
    resumed = torchrun(script(tmp_path, tiny, 3), str(tmp_path / "cut"), "resume")
    assert resumed.returncode == 0, resumed.stderr[-3000:]
    # bit-identical to the run that was never cut: rank 1 continued its own env, not rank 0's
    for rank in (0, 1):
        assert same(states(tmp_path / "straight", rank, 3)[2], states(tmp_path / "cut", rank, 3)[2])


def test_more_ranks_than_the_checkpoint_had_is_refused(tmp_path: Path, tiny: list[str]) -> None:
    one = alone(script(tmp_path, tiny, 1), str(tmp_path / "one"))
    assert one.returncode == 0, one.stderr[-3000:]
    two = torchrun(script(tmp_path, tiny, 2), str(tmp_path / "one"), "resume")
    assert two.returncode != 0
    assert "written by 1 process, so 2 processes cannot each continue their own generators" in two.stderr
