"""Training runs: smoke test, exact resume, resume after kill -9 and Ctrl-C, run directory."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
import torch
import yaml
from fake_env import PointMassEnv, fake_factory
from resumed import resumed

from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import list_checkpoints, load_checkpoint
from dronerace.learn.train import train

HERE = Path(__file__).parent


DEPTH_HW = (36, 64)
"""The toy env renders a depth group of this size, so the resume tests cover the latent noise too."""


def _run(tmp: Path, name: str, overrides: list[str], depth: bool = False, **kw) -> Path:
    return train("state", overrides, run_dir=tmp / name, env_factory=fake_factory(DEPTH_HW if depth else None),
                 **kw)


def _assert_same_training_state(a: dict, b: dict) -> None:
    assert a["iter"] == b["iter"]
    for key in ("actor_state_dict", "value_normalizer_state_dict"):
        for name, value in a[key].items():
            assert torch.equal(value, b[key][name]), f"{key}.{name}"
    opt_a, opt_b = a["optimizer_state_dict"]["state"], b["optimizer_state_dict"]["state"]
    for idx in opt_a:
        for name in ("exp_avg", "exp_avg_sq"):
            assert torch.equal(opt_a[idx][name], opt_b[idx][name])
    assert a["learning_rate"] == b["learning_rate"]
    for name, state in a["generator_states"].items():
        assert torch.equal(state, b["generator_states"][name]), name


def test_smoke_real_state_env(tmp_path: Path, tiny: list[str]) -> None:
    run = train("state", tiny + ["run.iterations=2", "run.save_interval=1"], run_dir=tmp_path / "run", seed=3)
    ckpts = list_checkpoints(run)
    assert [p.name for p in ckpts] == ["model_000001.pt", "model_000002.pt"]
    state = load_checkpoint(ckpts[-1])
    assert state["iter"] == 2 and state["obs_dims"] == {"policy": 56, "state": 18, "waypoints": 34,
                                                        "last_action": 4}
    lines = [json.loads(ln) for ln in (run / "progress.jsonl").read_text().splitlines()]
    assert [ln["iteration"] for ln in lines] == [1, 2]
    assert lines[-1]["Perf/samples_per_s"] > 0 and "Loss/kl" in lines[-1]
    cfg = yaml.safe_load((run / "config.yaml").read_text())
    assert cfg["env_preset"] == "state" and cfg["run"]["seed"] == 3 and cfg["env"]["obs"]["camera"] is False
    meta = json.loads((run / "meta.json").read_text())
    assert meta["starts"][0]["seed"] == 3 and "torch" in meta["starts"][0]["versions"]
    assert any((run / "tb").iterdir())


def test_resume_continues_bit_for_bit(tmp_path: Path, tiny: list[str]) -> None:
    full = _run(tmp_path, "full", tiny + ["run.iterations=3", "run.save_interval=1"], depth=True)
    part = tmp_path / "part"
    _assert_same_training_state(*resumed(full, part, env_factory=fake_factory(DEPTH_HW)))
    lines = [json.loads(ln)["iteration"] for ln in (part / "progress.jsonl").read_text().splitlines()]
    assert lines == [1, 2, 3]
    assert len(json.loads((part / "meta.json").read_text())["starts"]) == 2


class _InterruptingEnv(PointMassEnv):
    def __init__(self, *args, interrupt_at: int, **kw) -> None:
        super().__init__(*args, **kw)
        self.steps, self.interrupt_at = 0, interrupt_at

    def step(self, actions):
        self.steps += 1
        if self.steps == self.interrupt_at:
            raise KeyboardInterrupt
        return super().step(actions)


def test_ctrl_c_saves_last_iteration_and_resumes_exactly(tmp_path: Path, tiny: list[str]) -> None:
    overrides = tiny + ["run.iterations=3", "run.save_interval=100"]
    full = _run(tmp_path, "full", overrides)

    def interrupting(cfg, num_envs, device, seed):
        env = _InterruptingEnv(num_envs, device, seed, interrupt_at=12)  # inside iteration 2
        return env, env.generator

    with pytest.raises(KeyboardInterrupt):
        train("state", overrides, run_dir=tmp_path / "cut", env_factory=interrupting)
    assert [p.name for p in list_checkpoints(tmp_path / "cut")] == ["model_000001.pt"]
    train("state", [], resume=tmp_path / "cut", env_factory=fake_factory())
    _assert_same_training_state(load_checkpoint(full / "checkpoints" / "model_000003.pt"),
                                load_checkpoint(tmp_path / "cut" / "checkpoints" / "model_000003.pt"))


_KILLED_SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {here!r})
    from fake_env import PointMassEnv
    from dronerace.learn.train import train

    class Slow(PointMassEnv):
        def step(self, actions):
            import time
            time.sleep(0.01)
            return super().step(actions)

    def factory(cfg, n, device, seed):
        env = Slow(n, device, seed)
        return env, env.generator

    train("state", {overrides!r}, run_dir={run!r}, env_factory=factory)
""")


def test_killed_run_resumes_from_last_checkpoint(tmp_path: Path, tiny: list[str]) -> None:
    run = tmp_path / "killed"
    script = _KILLED_SCRIPT.format(here=str(HERE), run=str(run),
                                   overrides=tiny + ["run.iterations=1000", "run.save_interval=1", "run.torch_threads=1"])
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while len(list_checkpoints(run)) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        _, err = proc.communicate()
    assert len(list_checkpoints(run)) >= 2, err.decode()[-2000:]
    last = load_checkpoint(list_checkpoints(run)[-1])  # complete and readable, whatever was being written
    with (run / "progress.jsonl").open("a") as f:
        f.write('{"iteration": 99, "wall')  # a line cut short by the kill
    orphan = run / "checkpoints" / ".model_000099.pt.abc123.tmp"  # a save the kill interrupted
    orphan.write_bytes(b"partial")
    resumed_from = last["iter"]

    def factory(cfg, n, device, seed):
        env = PointMassEnv(n, device, seed)
        return env, env.generator

    train("state", [f"run.iterations={resumed_from + 1}"], resume=run, env_factory=factory)
    final = load_checkpoint(list_checkpoints(run)[-1])
    assert final["iter"] == resumed_from + 1
    assert not orphan.exists()  # the resume cleaned it up
    lines = [json.loads(ln)["iteration"] for ln in (run / "progress.jsonl").read_text().splitlines()]
    assert lines == list(range(1, resumed_from + 2))


def test_naive_keeps_one_set_of_tracks(tmp_path: Path, tiny: list[str]) -> None:
    envs = []

    def factory(cfg, n, device, seed):
        envs.append(PointMassEnv(n, device, seed))
        return envs[-1], envs[-1].generator

    train("state", tiny + ["run.iterations=3"], run_dir=tmp_path / "dr", env_factory=factory)
    train("state", tiny + ["run.iterations=3", "run.naive=true"], run_dir=tmp_path / "naive", env_factory=factory)
    train("state", tiny + ["run.iterations=3", "run.naive=true", "run.respawn=true"], run_dir=tmp_path / "respawn",
          env_factory=factory)
    assert [e.randomize_calls for e in envs] == [1 + 3, 1, 1]
    assert [e.reset_calls for e in envs] == [0, 0, 3]  # respawn: every rollout starts from fresh spawns
    goal = envs[2].goal.clone()
    with torch.inference_mode():  # the state of a run's env is inference tensors
        envs[2].reset()
    assert torch.equal(envs[2].goal, goal)  # ... on the same tracks


def test_bad_inputs_give_clear_errors(tmp_path: Path, tiny: list[str]) -> None:
    with pytest.raises(ConfigError, match="ppo.lerning_rate: unknown field; did you mean 'learning_rate'"):
        _run(tmp_path, "a", tiny + ["ppo.lerning_rate=1e-3"])
    with pytest.raises(ConfigError, match=r"env.camera.widht: unknown field; did you mean 'width'"):
        _run(tmp_path, "b", tiny + ["env.camera.widht=10"])
    with pytest.raises(ConfigError, match=r"ppo.gamma: 1.5 is out of range \[0, 1\]"):
        _run(tmp_path, "c", tiny + ["ppo.gamma=1.5"])
    with pytest.raises(ConfigError, match="does not divide num_envs"):
        _run(tmp_path, "d", tiny + ["ppo.minibatch_size=7"])
    with pytest.raises(ConfigError, match="unknown train config 'nope'"):
        train("nope", [], run_dir=tmp_path / "e")
    with pytest.raises(DroneraceError, match="not a run directory"):
        train("state", [], resume=tmp_path / "missing")
    _run(tmp_path, "f", tiny + ["run.iterations=1"])
    with pytest.raises(DroneraceError, match="already holds checkpoints; continue it with --resume"):
        _run(tmp_path, "f", tiny)
    with pytest.raises(DroneraceError, match="--seed cannot change a resumed run"):
        train("state", [], resume=tmp_path / "f", seed=1)
    with pytest.raises(ConfigError, match=r"--seed: run.seed: -1 is out of range"):
        _run(tmp_path, "g", tiny, seed=-1)


def test_torchrun_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    from dronerace.learn.train import _rank, _seed, distributed_device

    assert distributed_device("cuda") == "cuda" and _rank() == 0
    monkeypatch.setenv("WORLD_SIZE", "4")
    monkeypatch.setenv("LOCAL_RANK", "2")
    monkeypatch.setenv("RANK", "6")
    assert distributed_device("cuda") == "cuda:2"
    assert distributed_device("cuda:1") == "cuda:1"  # an explicit device is kept (rsl_rl then checks it)
    assert _rank() == 6
    seeds = {_seed(0, rank, stream) for rank in range(4) for stream in range(3)}
    assert len(seeds) == 12  # every rank and stream gets its own generator seed


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["float32", "bfloat16"])
def test_ppo_learns_the_toy_task(tmp_path: Path, precision: str) -> None:
    """Not only plumbing: 8 iterations take the toy drone from wandering (~40 steps) to reaching its goal,
    with the trunk in float32 or in bfloat16 (``policy.train_precision``)."""
    overrides = ["num_envs=64", "ppo.num_steps_per_env=40", "ppo.minibatch_size=640", "ppo.num_learning_epochs=5",
                 "run.iterations=8", "run.progress_bar=false", "policy.init_log_std=0.0",
                 f"policy.train_precision={precision}"]
    run = _run(tmp_path, "learn", overrides)
    lines = [json.loads(ln) for ln in (run / "progress.jsonl").read_text().splitlines()]
    assert lines[0]["Train/mean_episode_length"] > 35.0
    assert lines[-1]["Train/mean_episode_length"] < 28.0
    assert lines[-1]["Train/mean_reward"] > lines[0]["Train/mean_reward"] + 4.0


def test_sigterm_saves_the_last_iteration(tmp_path: Path, tiny: list[str]) -> None:
    run = tmp_path / "term"
    script = _KILLED_SCRIPT.format(here=str(HERE), run=str(run),
                                   overrides=tiny + ["run.iterations=1000", "run.save_interval=1000",
                                                     "run.torch_threads=1"])
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    progress = run / "progress.jsonl"
    deadline = time.monotonic() + 60
    while (not progress.is_file() or len(progress.read_text().splitlines()) < 2) and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert b"interrupted; saved iteration" in err, err.decode()[-2000:]
    saved = load_checkpoint(list_checkpoints(run)[-1])["iter"]
    assert saved >= 1  # no periodic save was due (save_interval 1000): this is the interrupt's checkpoint
    last_logged = json.loads(progress.read_text().splitlines()[-1])["iteration"]
    assert saved in (last_logged - 1, last_logged)  # a resume drops a logged-but-unsaved iteration


def test_diverging_run_stops_with_a_clear_error_and_keeps_its_last_finite_checkpoint(
        tmp_path: Path, tiny: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Losses that go NaN (a diverging learning rate) stop the run; the newest checkpoint is the
    last finite iteration and pruning removed nothing finite (issue: the run exited 0 and kept
    only NaN checkpoints)."""
    from dronerace.learn.runner import RandomizingRunner

    iterate = RandomizingRunner.iterate

    def poisoned(self):
        stats = iterate(self)
        if self.current_learning_iteration >= 4:
            with torch.no_grad():
                next(self.alg.actor.parameters()).fill_(float("nan"))
            stats.losses["value"] = float("nan")
        return stats

    monkeypatch.setattr(RandomizingRunner, "iterate", poisoned)
    with pytest.raises(DroneraceError, match=r"diverged at iteration 4: Loss/value = nan, parameter .* are not "
                                             r"finite; the last finite iteration \(3\) is saved in"):
        _run(tmp_path, "nan", tiny + ["run.iterations=8", "run.save_interval=1", "run.keep_checkpoints=2"])
    kept = list_checkpoints(tmp_path / "nan")
    assert [p.name for p in kept] == ["model_000002.pt", "model_000003.pt"]
    state = load_checkpoint(kept[-1])
    assert all(bool(torch.isfinite(t).all()) for t in state["actor_state_dict"].values())
    lines = (tmp_path / "nan" / "progress.jsonl").read_text().splitlines()
    assert [json.loads(ln)["iteration"] for ln in lines] == [1, 2, 3]  # the NaN iteration is not logged


def test_a_resume_that_diverges_at_once_leaves_the_checkpoint_it_resumed_from_alone(
        tmp_path: Path, tiny: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Found by the run-directory fuzzer: a resume that diverged in its first iteration rewrote
    model_000002.pt (the last finite iteration is the one it resumed from, on disk already)."""
    from dronerace.learn.runner import RandomizingRunner

    run = _run(tmp_path, "r", tiny + ["run.iterations=2", "run.save_interval=1"])
    path = run / "checkpoints" / "model_000002.pt"
    before, mtime = path.read_bytes(), path.stat().st_mtime_ns
    iterate = RandomizingRunner.iterate

    def poisoned(self):
        stats = iterate(self)
        stats.losses["value"] = float("nan")
        return stats

    monkeypatch.setattr(RandomizingRunner, "iterate", poisoned)
    with pytest.raises(DroneraceError, match=r"diverged at iteration 3: .* the last finite iteration \(2\) is saved "
                                             r"in .*model_000002\.pt"):
        train("state", ["run.iterations=4"], resume=run, env_factory=fake_factory())
    assert path.read_bytes() == before and path.stat().st_mtime_ns == mtime
    assert [p.name for p in list_checkpoints(run)] == ["model_000001.pt", "model_000002.pt"]


def test_a_run_directory_in_use_is_refused(tmp_path: Path, tiny: list[str]) -> None:
    """Two processes on one run directory mixed their configs, logs and checkpoints (issue)."""
    import fcntl

    run = _run(tmp_path, "busy", tiny)
    with (run / ".lock").open("a") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a running training process holds it
        lines = (run / "progress.jsonl").read_text()
        with pytest.raises(DroneraceError, match="another training process is using this run directory"):
            train("state", ["run.iterations=4"], resume=run, env_factory=fake_factory())
        assert (run / "progress.jsonl").read_text() == lines
    train("state", ["run.iterations=3"], resume=run, env_factory=fake_factory())  # free again: resumes


def test_resume_refuses_overrides_that_cannot_take_effect(tmp_path: Path, tiny: list[str]) -> None:
    """ppo.learning_rate on --resume was written to config.yaml but never used (issue)."""
    run = _run(tmp_path, "r", tiny)
    config = (run / "config.yaml").read_text()
    with pytest.raises(DroneraceError, match=r"ppo.learning_rate, ppo.schedule, env.world.generator.num_waypoints "
                                             r"cannot change on a resume"):
        train("state", ["ppo.learning_rate=0.0001", "ppo.schedule=fixed", "env.world.generator.num_waypoints=6"],
              resume=run, env_factory=fake_factory())
    with pytest.raises(DroneraceError, match="run.seed cannot change"):
        train("state", ["run.seed=3"], resume=run, env_factory=fake_factory())
    assert (run / "config.yaml").read_text() == config  # nothing written
    train("state", ["run.iterations=3", "run.save_interval=1"], resume=run, env_factory=fake_factory())


def test_resume_with_other_observation_sizes_is_a_clear_error(tmp_path: Path, tiny: list[str]) -> None:
    """A checkpoint whose observation sizes differ from the env's ended in a raw state-dict traceback (issue)."""
    run = _run(tmp_path, "obs", tiny)
    with pytest.raises(DroneraceError, match=r"the checkpoint's observation sizes .* differ from the env's"):
        train("state", ["run.iterations=3"], resume=run, env_factory=fake_factory(DEPTH_HW))


def test_a_run_directory_that_is_a_file_is_a_clear_error(tmp_path: Path, tiny: list[str]) -> None:
    (tmp_path / "taken").write_text("not a folder")
    with pytest.raises(DroneraceError, match="taken: cannot use the run directory"):
        train("state", tiny, run_dir=tmp_path / "taken", env_factory=fake_factory())


@pytest.mark.parametrize("stale", ["no_grad", "inference_mode"])
def test_training_runs_whatever_grad_mode_an_earlier_interrupt_left(tmp_path: Path, tiny: list[str], stale: str) -> None:
    """A Ctrl-C that lands inside the entry of a ``torch.no_grad()`` or ``torch.inference_mode()`` block
    leaves the thread's grad mode off (its ``__exit__`` never runs); the interrupt fuzzer, which trains
    in one process, then saw every later update fail ("element 0 of tensors does not require grad").
    Training in such a thread (a notebook: train, Ctrl-C, train again) still learns, and leaves the
    mode as it found it."""
    left = torch.no_grad() if stale == "no_grad" else torch.inference_mode()
    left.__enter__()  # what the interrupted entry left behind
    try:
        run = train("state", tiny + ["run.iterations=2"], run_dir=tmp_path / "run", env_factory=fake_factory())
        assert not torch.is_grad_enabled() or torch.is_inference_mode_enabled()  # still the caller's mode
    finally:
        left.__exit__(None, None, None)
    assert torch.is_grad_enabled() and not torch.is_inference_mode_enabled()
    assert [load_checkpoint(c)["iter"] for c in list_checkpoints(run)][-1] == 2


def test_a_second_ctrl_c_during_the_interrupt_save_does_not_abort_it(tmp_path: Path, tiny: list[str],
                                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    """Two Ctrl-C within a millisecond lost the interrupt save (issue)."""
    import dronerace.learn.train as train_module

    save = train_module.atomic_save

    def impatient(obj, path):
        os.kill(os.getpid(), signal.SIGINT)  # the user presses Ctrl-C again while it saves
        return save(obj, path)

    def interrupting(cfg, num_envs, device, seed):
        env = _InterruptingEnv(num_envs, device, seed, interrupt_at=12)
        return env, env.generator

    monkeypatch.setattr(train_module, "atomic_save", impatient)
    with pytest.raises(KeyboardInterrupt):
        train("state", tiny + ["run.iterations=3", "run.save_interval=100"], run_dir=tmp_path / "cut",
              env_factory=interrupting)
    assert [p.name for p in list_checkpoints(tmp_path / "cut")] == ["model_000001.pt"]
