"""The obstacle-density curriculum: its rule, its config checks, a run that moves it, resume."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from fake_env import fake_factory

from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import latest_checkpoint, load_checkpoint
from dronerace.learn.config import load_train_cfg
from dronerace.learn.curriculum import CurriculumCfg, DensityCurriculum
from dronerace.learn.train import train


def test_rule_rises_falls_and_stays_in_the_preset_range() -> None:
    cur = DensityCurriculum(CurriculumCfg(enabled=True, start=0.2, step=0.1, up=0.6, down=0.4), (0.0, 0.35))
    assert cur.density_scale == (0.0, 0.2)
    assert cur.update(0.7) == pytest.approx(0.3)
    assert cur.update(0.5) == pytest.approx(0.3)  # between down and up: stays
    assert cur.update(None) == pytest.approx(0.3)  # no episode ended: stays
    assert cur.update(0.9) == pytest.approx(0.35)  # capped by the preset's upper bound
    for _ in range(5):
        cur.update(0.1)
    assert cur.level == 0.0
    assert DensityCurriculum(CurriculumCfg(start=5.0), (0.1, 1.0)).level == 1.0


def test_config_rejects_naive_runs_and_inverted_thresholds() -> None:
    with pytest.raises(ConfigError, match="naive"):
        load_train_cfg("depth", ["curriculum.enabled=true", "run.naive=true"])
    with pytest.raises(ConfigError, match="run.respawn: only for naive runs"):
        load_train_cfg("state", ["run.respawn=true"])
    with pytest.raises(ConfigError, match="curriculum.down"):
        load_train_cfg("depth", ["curriculum.down=0.9", "curriculum.up=0.5"])


def test_needs_the_racing_env(tmp_path: Path, tiny: list[str]) -> None:
    with pytest.raises(DroneraceError, match="racing env"):
        train("state", tiny + ["curriculum.enabled=true"], run_dir=tmp_path / "r", env_factory=fake_factory(None))


def test_run_moves_the_bound_logs_it_and_resumes_it(tmp_path: Path, tiny: list[str]) -> None:
    # up = down = 0: every iteration with an ended episode raises the bound by 0.1
    cur = ["curriculum.enabled=true", "curriculum.start=0.1", "curriculum.step=0.1", "curriculum.up=0.0",
           "curriculum.down=0.0", "env.world.obstacles.density_scale=[0.0,0.5]", "env.episode.max_steps=4"]
    run = train("state", tiny + cur + ["run.iterations=2", "run.save_interval=1"], run_dir=tmp_path / "run")
    lines = [json.loads(ln) for ln in (run / "progress.jsonl").read_text().splitlines()]
    assert [round(ln["Curriculum/density_max"], 6) for ln in lines] == [0.2, 0.3]
    assert load_checkpoint(latest_checkpoint(run))["curriculum_level"] == pytest.approx(0.3)
    train("state", ["run.iterations=3"], resume=run)
    last = json.loads((run / "progress.jsonl").read_text().splitlines()[-1])
    assert last["iteration"] == 3 and last["Curriculum/density_max"] == pytest.approx(0.4)
