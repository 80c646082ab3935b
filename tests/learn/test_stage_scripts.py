"""scripts/stages.sh, the pipeline scripts' stage runner (how RANKS splits a preset over processes), and
scripts/train_shipped.sh's stages with a stand-in CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TORCHRUN = "-m torch.distributed.run --standalone --nproc_per_node=2 -m dronerace.cli train"
"""How scripts/stages.sh starts a two-rank stage (after ``$PYTHON``)."""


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


def _fake_cli(tmp_path: Path) -> dict:
    """Stand-ins for the training CLI: each records its arguments and leaves a checkpoint in the
    run dir it was given (or resumed), so the pipeline script runs end to end in a second."""
    log = tmp_path / "calls.txt"
    record = f"""echo "$*" >> {log}
d=$(echo "$*" | sed -n 's/.*--run-dir \\([^ ]*\\).*/\\1/p; s/.*--resume \\([^ ]*\\).*/\\1/p')
if [ -n "$d" ]; then mkdir -p "$d/checkpoints" && touch "$d/checkpoints/model_000001.pt"; fi
"""
    dronerace, python = tmp_path / "dronerace", tmp_path / "python"
    dronerace.write_text(f"#!/bin/bash\n{record}")
    # torchrun goes through `$PYTHON -m torch.distributed.run`; `split` needs the real interpreter
    python.write_text(f'#!/bin/bash\nif [ "$1" = "-m" ]; then\n{record}exit 0\nfi\nexec {sys.executable} "$@"\n')
    for f in (dronerace, python):
        f.chmod(0o755)
    return {"PATH": "/usr/bin:/bin", "DRONERACE": str(dronerace), "PYTHON": str(python), "LOG": str(log)}


def _train_shipped(env: dict, runs: Path) -> list[str]:
    out = subprocess.run(["bash", "scripts/train_shipped.sh", str(runs)], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return Path(env["LOG"]).read_text().splitlines()


STAGES = (("depth_structured", "num_envs=256 ppo.minibatch_size=8192"),
          ("depth_long_structured", "num_envs=256 ppo.minibatch_size=12800"),
          ("depth_union_wide_structured", "num_envs=256 ppo.minibatch_size=12800"),
          ("depth_union_wide_structured_dense", "num_envs=256 ppo.minibatch_size=12800"))
"""Stages 2-5 of the shipped chain and their per-rank splits."""


def _interpolate(runs: Path) -> str:
    """The chain's last call: the shipped policy, stages 4 and 5 interpolated at 0.5."""
    four, five = (f"{runs}/{stage}/checkpoints/model_000001.pt" for stage, _ in STAGES[-2:])
    return f"interpolate {four} {five} --alpha 0.5 --out {runs}/shipped.pt"


@pytest.mark.parametrize("ranks", [None, "2"])  # the default, and RANKS=2 given: stage 1 stays one process
def test_train_shipped_runs_stage_1_on_one_process_and_stages_2_to_5_on_two(tmp_path: Path, ranks: str | None) -> None:
    env, runs = _fake_cli(tmp_path) | ({"RANKS": ranks} if ranks else {}), tmp_path / "runs"
    calls = _train_shipped(env, runs)
    assert len(calls) == 6
    assert calls[0] == f"train --config state --run-dir {runs}/state --seed 0 run.progress_bar=false"
    previous = "state"
    for call, (stage, split) in zip(calls[1:5], STAGES):
        assert call == (f"{TORCHRUN} --config {stage} --run-dir {runs}/{stage} --seed 0 run.progress_bar=false {split} "
                        f"policy.warm_start={runs}/{previous}/checkpoints/model_000001.pt")
        previous = stage
    assert calls[5] == _interpolate(runs)
    # run again: every stage resumes its run instead of starting a new one; the interpolation is redone
    again = _train_shipped(env, runs)[6:]
    assert again[0] == f"train --resume {runs}/state run.progress_bar=false"
    assert again[1:5] == [f"{TORCHRUN} --resume {runs}/{s} run.progress_bar=false" for s, _ in STAGES]
    assert again[5:] == [_interpolate(runs)]


def test_train_shipped_with_one_rank_runs_every_stage_in_one_process(tmp_path: Path) -> None:
    env = _fake_cli(tmp_path) | {"RANKS": "1"}
    calls = _train_shipped(env, tmp_path / "runs")
    assert [c.split()[:3] for c in calls[:5]] == [["train", "--config", s] for s in ("state", *(s for s, _ in STAGES))]
    assert calls[5:] == [_interpolate(tmp_path / "runs")]
