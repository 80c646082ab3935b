"""Teacher -> student: a privileged PPO teacher and DAgger rounds on the toy env, and on the real env."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from fake_env import fake_factory
from test_train import DEPTH_HW, _assert_same_training_state

from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import checkpoint_env, latest_checkpoint, load_checkpoint
from dronerace.learn.config import DaggerCfg, load_train_cfg
from dronerace.learn.dagger import teacher_share
from dronerace.learn.export import export_onnx
from dronerace.learn.policy import load_policy
from dronerace.learn.train import train

GEOMETRY_WIDTH = 5


def _teacher(tmp: Path, tiny: list[str], iterations: int = 2, extra: list[str] | None = None) -> Path:
    """A PPO teacher on the toy env that reads the privileged group."""
    return train("state", tiny + [f"run.iterations={iterations}"] + (extra or []), run_dir=tmp / "teacher",
                 env_factory=fake_factory(None, geometry=GEOMETRY_WIDTH))


def _student(tmp: Path, name: str, tiny: list[str], teacher: Path, extra: list[str] | None = None,
             geometry: int = GEOMETRY_WIDTH) -> Path:
    return train("state", tiny + ["encoder.kind=flat", f"dagger.teacher={teacher}"] + (extra or []),
                 run_dir=tmp / name, env_factory=fake_factory(DEPTH_HW, geometry=geometry))


def _lines(run: Path) -> list[dict]:
    return [json.loads(ln) for ln in (run / "progress.jsonl").read_text().splitlines()]


def test_teacher_share_schedule_hand_values():
    cfg = DaggerCfg(teacher="t", teacher_share=0.5, share_decay=0.5, share_min=0.1)
    assert [teacher_share(cfg, i) for i in range(4)] == [0.5, 0.25, 0.125, 0.1]


def test_two_iteration_teacher_then_two_dagger_rounds(tmp_path: Path, tiny: list[str]) -> None:
    teacher = _teacher(tmp_path, tiny)
    t_state = load_checkpoint(latest_checkpoint(teacher))
    assert t_state["obs_dims"]["geometry"] == GEOMETRY_WIDTH
    assert load_policy(teacher).groups == ["geometry", "state", "waypoints", "last_action"]

    student = _student(tmp_path, "student", tiny, teacher, ["run.iterations=2"])
    lines = _lines(student)
    assert [ln["Student/teacher_share"] for ln in lines] == [0.5, 0.4]
    for line in lines:
        assert line["Loss/imitation"] >= 0 and line["Student/action_gap"] >= 0
        assert line["Loss/learning_rate"] == 5e-4
    # the student reads the depth features, never the teacher's privileged group
    s_state = load_checkpoint(latest_checkpoint(student))
    assert "geometry" not in s_state["obs_dims"]
    assert load_policy(student).groups == ["latent", "state", "waypoints", "last_action"]


def test_dagger_resume_continues_bit_for_bit(tmp_path: Path, tiny: list[str]) -> None:
    teacher = _teacher(tmp_path, tiny)
    full = _student(tmp_path, "full", tiny, teacher, ["run.iterations=3", "run.save_interval=1"])
    part = tmp_path / "part"
    shutil.copytree(full, part)
    (part / "checkpoints" / "model_000003.pt").unlink()
    train("state", [], resume=part, env_factory=fake_factory(DEPTH_HW, geometry=GEOMETRY_WIDTH))
    _assert_same_training_state(load_checkpoint(full / "checkpoints" / "model_000003.pt"),
                                load_checkpoint(part / "checkpoints" / "model_000003.pt"))


@pytest.mark.slow
def test_the_student_learns_to_imitate_and_fly_like_the_teacher(tmp_path: Path) -> None:
    """Not only plumbing: a teacher that learned the toy task (PPO on its privileged goal offset) is
    imitated: the imitation loss and the action gap fall, and the envs the student flies (three in
    four) reach their goals as the teacher's do.

    The teacher keeps a quarter of the envs (``dagger.share_min=0.25``) and each round takes 10 epochs:
    with the default floor (1/16) and 5 epochs the loss fell for four rounds and then, on an Intel Xeon,
    rose again (0.36 -> 0.23 -> 0.5-0.8; on an AMD EPYC it had fallen to 0.06), a closed loop that float
    rounding tipped one way or the other. So set, it fell the whole way at learning rates 5e-4, 1e-3
    and 2e-3 on the Xeon."""
    learn = ["num_envs=64", "ppo.num_steps_per_env=40", "ppo.minibatch_size=640", "ppo.num_learning_epochs=5",
             "run.progress_bar=false"]
    teacher = _teacher(tmp_path, learn, iterations=8, extra=["policy.init_log_std=0.0"])
    assert _lines(teacher)[-1]["Train/mean_episode_length"] < 28.0  # the teacher does reach its goals
    student = _student(tmp_path, "student", learn, teacher, ["run.iterations=12", "dagger.learning_rate=1e-3",
                                                             "dagger.share_min=0.25", "ppo.num_learning_epochs=10"])
    lines = _lines(student)

    def last3(key: str) -> float:
        return sum(ln[key] for ln in lines[-3:]) / 3

    # measured (Intel Xeon): loss 0.25 -> 0.006, gap 1.24 -> 0.09, episode length 19 -> 12 (last three rounds)
    assert last3("Loss/imitation") < 0.3 * lines[0]["Loss/imitation"]
    assert last3("Student/action_gap") < 0.5 * lines[0]["Student/action_gap"]
    # the student flies 75 % of the envs in the last rounds: their episodes end at the goal, as the teacher's
    assert last3("Train/mean_episode_length") < 28.0


def test_bad_teachers_give_clear_errors(tmp_path: Path, tiny: list[str]) -> None:
    with pytest.raises(DroneraceError, match="dagger.teacher: .*nowhere.pt not found"):
        _student(tmp_path, "s1", tiny, tmp_path / "nowhere.pt")
    teacher = _teacher(tmp_path, tiny)
    with pytest.raises(DroneraceError, match="reads 'geometry' of width 5, the env gives no such group"):
        _student(tmp_path, "s2", tiny, teacher, geometry=0)
    with pytest.raises(DroneraceError, match="reads 'geometry' of width 5, the env gives width 7"):
        _student(tmp_path, "s3", tiny, teacher, geometry=7)
    depth_teacher = train("state", tiny + ["run.iterations=1", "encoder.kind=flat"], run_dir=tmp_path / "dt",
                          env_factory=fake_factory(DEPTH_HW))
    with pytest.raises(DroneraceError, match="reads the depth image; a teacher must fly without a camera"):
        _student(tmp_path, "s4", tiny, depth_teacher)
    with pytest.raises(ConfigError, match="dagger.share_min: 0.6 is above teacher_share 0.5"):
        load_train_cfg("student", ["dagger.share_min=0.6"])


def test_a_teacher_cannot_be_exported(tmp_path: Path, tiny: list[str]) -> None:
    teacher = _teacher(tmp_path, tiny)
    with pytest.raises(DroneraceError, match="privileged 'geometry' group, which no drone has"):
        export_onnx(latest_checkpoint(teacher), tmp_path / "t.onnx")


def test_real_env_teacher_and_student_presets(tmp_path: Path, tiny: list[str]) -> None:
    """The shipped presets on the real env (4 envs, a 9x16 depth image): teacher, then student."""
    short = tiny + ["run.iterations=2", "ppo.num_steps_per_env=8"]
    teacher = train("teacher", short, run_dir=tmp_path / "teacher")
    assert load_checkpoint(latest_checkpoint(teacher))["obs_dims"]["geometry"] == 16 * 17 + 1
    student = train("student", short + [f"dagger.teacher={teacher}"], run_dir=tmp_path / "student")
    assert load_policy(student).groups == ["latent", "state", "waypoints", "last_action"]
    # the student's env computed the teacher's group in training; the env it is evaluated in does not
    s_state, t_state = load_checkpoint(latest_checkpoint(student)), load_checkpoint(latest_checkpoint(teacher))
    assert s_state["config"]["env"]["obs"]["geometry"] == 16 and checkpoint_env(s_state, "s").obs.geometry == 0
    assert checkpoint_env(t_state, "t").obs.geometry == 16
    assert "Student/action_gap" in _lines(student)[-1]
