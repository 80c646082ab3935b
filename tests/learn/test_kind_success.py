"""The rollout's first-episode success per segment kind: which kinds are logged, the statistic on a
hand-made batch (one process and two torchrun ranks), and a tiny training with the kinds on that logs it."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import torch

from dronerace.env.config import load_env_cfg
from dronerace.env.randomize import drawn_kinds
from dronerace.learn.runner import FIRST_EPISODE_FINISH, _EpisodeTracker, kind_finish_key
from dronerace.learn.train import train
from dronerace.world.kind_config import SegmentKind

HERE = Path(__file__).parent
PAPER, ZIGZAG, VERTICAL = SegmentKind.PAPER, SegmentKind.ZIGZAG, SegmentKind.VERTICAL
BATCH_KIND = (PAPER, ZIGZAG, ZIGZAG, PAPER, ZIGZAG)
"""Kinds of the hand-made batch's 5 envs."""


def feed(tracker: _EpisodeTracker, kind: tuple[int, ...]) -> None:
    """Two steps of 5 envs of ``kind``: step 1 ends envs 0 (finish) and 1 (crash); step 2 ends env 0
    again (not a first episode: not counted), 2 (finish), 3 (crash) and 4 (finish)."""
    world_kind = torch.tensor(kind)
    tracker.restart(world_kind)
    world_kind.fill_(int(VERTICAL))  # worlds redrawn as episodes end: the first episodes' kinds stay
    for dones, finish in (([1, 1, 0, 0, 0], [1.0, 0.0]), ([1, 0, 1, 1, 1], [0.0, 1.0, 0.0, 1.0])):
        tracker.add(torch.zeros(5), torch.tensor(dones, dtype=torch.float32),
                    {"log": {"Episode_Termination/finish": torch.tensor(finish)}})


def test_drawn_kinds_are_those_of_a_share_above_zero() -> None:
    kinds = "world.generator.kinds"
    assert drawn_kinds(load_env_cfg("state")) == ()
    assert drawn_kinds(load_env_cfg("state", [f"{kinds}.zigzag.share=0.3", f"{kinds}.walls.share=0.2"])) == (
        PAPER, ZIGZAG, SegmentKind.WALLS)
    assert drawn_kinds(load_env_cfg("state", [f"{kinds}.zigzag.share=0.5", f"{kinds}.vertical.share=0.5"])) == (
        ZIGZAG, VERTICAL)  # nothing left to the paper's segments
    assert drawn_kinds(load_env_cfg("state", [f"{kinds}.zigzag.share=0.5", "episode.mode=track",
                                              "episode.track=circle"])) == ()


def test_per_kind_success_on_a_hand_made_batch() -> None:
    tracker = _EpisodeTracker(5, "cpu", kinds=(PAPER, ZIGZAG, VERTICAL))
    feed(tracker, BATCH_KIND)
    out = tracker.summary()
    # first episodes: paper envs 0 (finish), 3 (crash); zigzag envs 1 (crash), 2, 4 (finish); no vertical env
    assert out[FIRST_EPISODE_FINISH] == pytest.approx(3 / 5)
    assert out[kind_finish_key(PAPER)] == pytest.approx(1 / 2)
    assert out["Train/first_episode_finish/zigzag"] == pytest.approx(2 / 3)
    assert kind_finish_key(VERTICAL) not in out
    assert not any(k.startswith(f"{FIRST_EPISODE_FINISH}/") for k in tracker.summary())  # the counts were reset
    plain = _EpisodeTracker(5, "cpu")  # kinds off: nothing new
    feed(plain, BATCH_KIND)
    assert [k for k in plain.summary() if k.startswith(FIRST_EPISODE_FINISH)] == [FIRST_EPISODE_FINISH]


_SCRIPT = textwrap.dedent("""
    import json, os, sys
    import torch
    sys.path.insert(0, {here!r})
    from test_kind_success import BATCH_KIND, PAPER, VERTICAL, ZIGZAG, feed
    from dronerace.learn.runner import _EpisodeTracker

    rank = int(os.environ["RANK"])
    torch.distributed.init_process_group("gloo")
    tracker = _EpisodeTracker(5, "cpu", reduce=True, kinds=(PAPER, ZIGZAG, VERTICAL))
    feed(tracker, BATCH_KIND if rank == 0 else (ZIGZAG,) * 5)
    with open(f"{{sys.argv[1]}}_rank{{rank}}.json", "w") as out:
        json.dump(tracker.summary(), out)
    torch.distributed.destroy_process_group()
""")


def test_per_kind_success_is_summed_over_torchrun_ranks(tmp_path: Path) -> None:
    script = tmp_path / "ranks.py"
    script.write_text(_SCRIPT.format(here=str(HERE)))
    done = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node=2",
                           str(script), str(tmp_path / "summary")], capture_output=True, text=True, timeout=240,
                          env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr[-3000:]
    outs = [json.loads((tmp_path / f"summary_rank{rank}.json").read_text()) for rank in (0, 1)]
    assert outs[0] == outs[1]
    # rank 0 the batch above, rank 1 the same episodes all zigzag (3 of 5 finish)
    assert outs[0][FIRST_EPISODE_FINISH] == pytest.approx(6 / 10)
    assert outs[0][kind_finish_key(PAPER)] == pytest.approx(1 / 2)
    assert outs[0][kind_finish_key(ZIGZAG)] == pytest.approx(5 / 8)
    assert kind_finish_key(VERTICAL) not in outs[0]


def test_a_tiny_training_with_kinds_logs_each_kinds_success(tmp_path: Path, tiny: list[str]) -> None:
    # 4-step episodes in 8-step rollouts: every env's first episode ends; 16 envs: both kinds drawn
    kinds = ["env.world.generator.kinds.zigzag.share=0.5", "env.world.generator.kinds.small_gates.share=0.5"]
    run = train("state", tiny + kinds + ["num_envs=16", "env.episode.max_steps=4", "run.iterations=2"],
                run_dir=tmp_path / "run")
    lines = [json.loads(ln) for ln in (run / "progress.jsonl").read_text().splitlines()]
    assert len(lines) == 2
    for line in lines:
        per_kind = {k: v for k, v in line.items() if k.startswith(f"{FIRST_EPISODE_FINISH}/")}
        assert set(per_kind) == {kind_finish_key(ZIGZAG), kind_finish_key(SegmentKind.SMALL_GATES)}
        assert all(0.0 <= v <= 1.0 for v in per_kind.values())
