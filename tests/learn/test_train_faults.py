"""Training runs under faults and hostile run directories: a diverged optimizer or value normalizer,
a second Ctrl-C at any moment, a full disk, refused starts, damaged run files (issue "Hostile inputs
and faults, second round")."""

from __future__ import annotations

import fcntl
import json
import math
import re
import shlex
import signal
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import torch
from fake_env import PointMassEnv, fake_factory
from full_disk import FullDisk, full_disk  # noqa: F401 (a fixture)

import dronerace.learn.signals as signals_module
import dronerace.learn.train as train_module
from dronerace.atomic import WriteError
from dronerace.cli import main
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import list_checkpoints, load_checkpoint
from dronerace.learn.run_dir import RunLog
from dronerace.learn.runner import RandomizingRunner
from dronerace.learn.train import train


def _run(tmp: Path, name: str, overrides: list[str], **kw) -> Path:
    return train("state", overrides, run_dir=tmp / name, env_factory=fake_factory(), **kw)


def _all_finite(state: dict) -> bool:
    def walk(v) -> bool:
        if isinstance(v, torch.Tensor):
            return not v.is_floating_point() or bool(torch.isfinite(v).all())
        if isinstance(v, float):
            return math.isfinite(v)
        if isinstance(v, dict):
            return all(walk(x) for x in v.values())
        if isinstance(v, (list, tuple)):
            return all(walk(x) for x in v)
        return True
    return walk(state)


# ---- 1. the "last finite" checkpoint is finite in every tensor --------------------------------

def _poison_normalizer(alg) -> None:
    alg.value_normalizer._var.fill_(float("inf"))


def _poison_adam(alg) -> None:
    next(iter(alg.optimizer.state.values()))["exp_avg_sq"].fill_(float("inf"))


@pytest.mark.parametrize("poison, named", [(_poison_normalizer, "value normalizer _var"),
                                           (_poison_adam, r"optimizer state\.0\.exp_avg_sq")])
def test_a_diverged_optimizer_or_value_normalizer_is_never_saved_as_finite(
        tmp_path: Path, tiny: list[str], monkeypatch: pytest.MonkeyPatch, poison, named: str) -> None:
    """The "last finite" checkpoint of a diverged run held an inf value normalizer, so --resume
    diverged again at once; and the message advised --resume with another learning rate, which
    --resume refuses (issue)."""
    iterate = RandomizingRunner.iterate

    def poisoned(self):
        stats = iterate(self)
        if self.current_learning_iteration == 3:  # the losses stay finite: only the state is poisoned
            with torch.no_grad():
                poison(self.alg)
        return stats

    monkeypatch.setattr(RandomizingRunner, "iterate", poisoned)
    with pytest.raises(DroneraceError, match=rf"diverged at iteration 3: {named} is not finite; the last "
                                             r"finite iteration \(2\) is saved in") as err:
        _run(tmp_path, "nan", tiny + ["run.iterations=6", "run.save_interval=1"])
    monkeypatch.undo()
    run = tmp_path / "nan"
    assert [p.name for p in list_checkpoints(run)] == ["model_000001.pt", "model_000002.pt"]
    assert _all_finite(load_checkpoint(list_checkpoints(run)[-1]))
    message = str(err.value)
    assert "\n" not in message
    # the advice works as given: a new run from the checkpoint with a lower learning rate
    advice = shlex.split(message.split("e.g. dronerace train ", 1)[1].split(" (or", 1)[0])
    assert advice[0] == "--config" and advice[2].startswith("policy.warm_start=") and "model_000002.pt" in advice[2]
    assert advice[3].startswith("ppo.learning_rate=")
    again = train(advice[1], advice[2:] + ["run.iterations=1"], run_dir=tmp_path / "again",
                  env_factory=fake_factory())
    assert load_checkpoint(list_checkpoints(again)[-1])["iter"] == 1


def test_resume_refuses_a_checkpoint_that_is_not_finite(tmp_path: Path, tiny: list[str]) -> None:
    """A checkpoint an older version saved as "last finite" (inf in its value normalizer) is refused."""
    run = _run(tmp_path, "old", tiny + ["run.iterations=1"])
    path = list_checkpoints(run)[-1]
    state = torch.load(path, weights_only=True)
    state["value_normalizer_state_dict"]["_var"].fill_(float("inf"))
    torch.save(state, path)
    with pytest.raises(DroneraceError, match=r"model_000001.pt: value normalizer _var is not finite \(saved by a "
                                             r"run that diverged\); --resume would diverge again"):
        train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())


# ---- 2. a second Ctrl-C anywhere between the first one and the end of its save -------------------

_FILES = {train_module.__file__, signals_module.__file__}
_WATCHED = {"run", "_handler", "disarm", "held", "_blocked", "note", "_save"}
"""The functions of train.py and signals.py in whose lines the second Ctrl-C is injected (not ``train``
and the run lock: a signal there could reach pytest after ``train`` returned)."""


class _SecondCtrlC:
    """Sends SIGINT at the ``k``-th line executed in :data:`_WATCHED` functions after
    :meth:`start` (which the env calls just before it sends the first SIGINT)."""

    def __init__(self, k: int) -> None:
        self.k, self.seen, self.where = k, 0, None
        self.previous = None

    def start(self) -> None:
        self.previous = sys.gettrace()
        sys.settrace(self._call)
        frame = sys._getframe()
        while frame is not None:  # the frames already on the stack (run) trace their lines too
            if frame.f_code.co_filename in _FILES:
                frame.f_trace = self._line
            frame = frame.f_back

    def stop(self) -> None:
        sys.settrace(self.previous)

    def _call(self, frame, event, arg):
        return self._line if frame.f_code.co_filename in _FILES else None

    def _line(self, frame, event, arg):
        if event == "line" and self.where is None and frame.f_code.co_name in _WATCHED:
            self.seen += 1
            if self.seen == self.k:
                self.where = f"{frame.f_code.co_name}:{frame.f_lineno}"
                signal.raise_signal(signal.SIGINT)  # to this thread: handled at the next line, whatever the load
        return self._line


class _CtrlCEnv(PointMassEnv):
    """Sends a real SIGINT (the first Ctrl-C) in its 12th step (inside iteration 2)."""

    def __init__(self, *args, injector: _SecondCtrlC, **kw) -> None:
        super().__init__(*args, **kw)
        self.steps, self.injector = 0, injector

    def step(self, actions):
        self.steps += 1
        if self.steps == 12:
            self.injector.start()
            signal.raise_signal(signal.SIGINT)  # to this thread: handled at the next line, whatever the load
        return super().step(actions)


def test_a_second_ctrl_c_at_any_moment_before_the_save_does_not_lose_it(tmp_path: Path, tiny: list[str]) -> None:
    """Two Ctrl-C in quick succession lost the interrupt save in 5 of 30 tries (issue): a second one
    that came while the first KeyboardInterrupt unwound, before the save had ignored the signals,
    aborted it. Here the second Ctrl-C comes at each line in turn, from the first one's signal
    handler to the interrupt save."""
    overrides = tiny + ["run.iterations=3", "run.save_interval=100"]
    places = []
    # a terminal's Ctrl-C handler, whatever an earlier test left (an ignored SIGINT stays ignored in train)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _each_second_ctrl_c(tmp_path, overrides, places)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler, "train left its handler"
    finally:
        signal.signal(signal.SIGINT, previous)
    assert any(p.startswith("run:") for p in places), places


def _each_second_ctrl_c(tmp_path: Path, overrides: list[str], places: list[str]) -> None:
    """Train with the second Ctrl-C at the k-th watched line, k = 1, 2, ... up to the save; ``places``
    collects where each came."""
    for k in range(1, 60):
        injector = _SecondCtrlC(k)

        def factory(cfg, num_envs, device, seed, injector=injector):
            env = _CtrlCEnv(num_envs, device, seed, injector=injector)
            return env, env.generator

        run = tmp_path / f"cut{k}"
        try:
            with pytest.raises(KeyboardInterrupt):
                train("state", overrides, run_dir=run, env_factory=factory)
        finally:
            injector.stop()
        if injector.where is None:
            break
        places.append(injector.where)
        assert [p.name for p in list_checkpoints(run)] == ["model_000001.pt"], f"second Ctrl-C at {injector.where}"
        if injector.where.startswith("_save:"):
            break  # from here on the save runs with the signals ignored (test_train.py tests a Ctrl-C in it)


def test_a_ctrl_c_during_the_log_write_is_taken_once_the_write_is_done(
        tmp_path: Path, tiny: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """A SIGINT that landed inside ``threading.Condition.wait`` in TensorBoard's event queue (during
    the log write) broke the lock, and the run ended in "release unlocked lock" (the fuzzer, 1 of 1,606
    cases). The iteration's bookkeeping now finishes, then the interrupt saves that iteration."""
    finished: list[int] = []
    original = RunLog.write

    def write(self, it: int, *args) -> None:
        if it == 2:
            signal.raise_signal(signal.SIGINT)  # handled at the next line: before, it raised there
            finished.append(it)
        original(self, it, *args)

    monkeypatch.setattr(RunLog, "write", write)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            _run(tmp_path, "run", tiny + ["run.iterations=5", "run.save_interval=100"])
    finally:
        signal.signal(signal.SIGINT, previous)
    assert finished == [2]
    run = tmp_path / "run"
    assert [p.name for p in list_checkpoints(run)] == ["model_000002.pt"]
    assert [json.loads(line)["iteration"] for line in (run / "progress.jsonl").read_text().splitlines()] == [1, 2]


def test_a_ctrl_c_while_a_finished_run_closes_its_logs_is_dropped(
        tmp_path: Path, tiny: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Closing the logs flushes TensorBoard's queue (its locks, as in the write above); the run has
    finished and is saved, so a Ctrl-C then is dropped, not raised inside the flush."""
    finished: list[bool] = []
    original = RunLog.close

    def close(self, *args, **kw) -> None:
        signal.raise_signal(signal.SIGINT)  # handled at the next line: before, it raised there
        finished.append(True)
        original(self, *args, **kw)

    monkeypatch.setattr(RunLog, "close", close)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        run = _run(tmp_path, "run", tiny + ["run.iterations=2"])
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler, "train left its handler"
    finally:
        signal.signal(signal.SIGINT, previous)
    assert finished == [True]
    assert [p.name for p in list_checkpoints(run)] == ["model_000002.pt"]


# ---- 3. a full disk ---------------------------------------------------------------------------

def _fill_at(disk: FullDisk, iteration: int, free: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """Leave ``free`` bytes on ``disk`` once iteration ``iteration`` has run."""
    iterate = RandomizingRunner.iterate

    def filling(self):
        stats = iterate(self)
        if self.current_learning_iteration == iteration:
            disk.free = free
        return stats

    monkeypatch.setattr(RandomizingRunner, "iterate", filling)


def _progress(run: Path) -> list[int]:
    return [json.loads(ln)["iteration"] for ln in (run / "progress.jsonl").read_text().splitlines()]


@pytest.mark.parametrize("free, failed", [(0, "progress.jsonl"), (50_000, "checkpoints/model_000003.pt")])
def test_a_full_disk_is_a_clear_error_that_keeps_the_last_good_checkpoint(
        tmp_path: Path, tiny: list[str], monkeypatch: pytest.MonkeyPatch, full_disk: FullDisk,  # noqa: F811
        free: int, failed: str) -> None:
    """A full disk ended `train` in torch's RuntimeError "unexpected pos" (issue). 50 kB hold a progress
    line but not a checkpoint."""
    _fill_at(full_disk, 3, free, monkeypatch)
    run = tmp_path / "full"
    with pytest.raises(WriteError, match=rf"^no space left on device writing {re.escape(str(run / failed))}; "
                                         rf"{re.escape(str(run))} keeps its last good checkpoint model_000002.pt; "
                                         "free some space, then continue with --resume") as err:
        _run(tmp_path, "full", tiny + ["run.iterations=5", "run.save_interval=1"])
    assert "\n" not in str(err.value)
    assert full_disk.refused >= 1
    assert [p.name for p in list_checkpoints(run)] == ["model_000001.pt", "model_000002.pt"]
    assert load_checkpoint(list_checkpoints(run)[-1])["iter"] == 2
    assert not [p for p in run.rglob("*.tmp*")]  # no temporary file left
    assert _progress(run) == ([1, 2] if free == 0 else [1, 2, 3])  # whole lines only
    monkeypatch.undo()  # space again
    train("state", [], resume=run, env_factory=fake_factory())
    assert _progress(run) == [1, 2, 3, 4, 5]
    assert load_checkpoint(list_checkpoints(run)[-1])["iter"] == 5


def test_a_full_disk_at_a_resume_leaves_config_and_meta_whole(tmp_path: Path, tiny: list[str],
                                                              full_disk: FullDisk) -> None:  # noqa: F811
    """config.yaml and meta.json were rewritten in place at every start: a full disk left them cut
    (and an empty config.yaml then resumed as all defaults)."""
    run = _run(tmp_path, "r", tiny + ["run.iterations=1"])
    before = {name: (run / name).read_bytes() for name in ("config.yaml", "meta.json", "progress.jsonl")}
    full_disk.free = 100  # less than config.yaml
    with pytest.raises(WriteError, match=rf"^no space left on device writing {re.escape(str(run / 'config.yaml'))}; "
                                         r".* keeps its last good checkpoint model_000001.pt"):
        train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    assert {name: (run / name).read_bytes() for name in before} == before
    assert not [p for p in run.rglob("*.tmp*")]
    full_disk.free = len(before["config.yaml"]) + 50  # config.yaml fits, meta.json does not
    with pytest.raises(WriteError, match=rf"writing {re.escape(str(run / 'meta.json'))}"):
        train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    assert (run / "meta.json").read_bytes() == before["meta.json"]
    assert "iterations: 2" in (run / "config.yaml").read_text()  # replaced whole
    full_disk.free = math.inf
    train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    assert len(json.loads((run / "meta.json").read_text())["starts"]) == 2


def test_a_full_tensorboard_disk_is_a_clear_error(tmp_path: Path, tiny: list[str],
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    from torch.utils.tensorboard import SummaryWriter

    def full(self, *args, **kw):
        raise OSError(28, "No space left on device")  # what the event writer's thread re-raises

    monkeypatch.setattr(SummaryWriter, "add_scalar", full)
    with pytest.raises(WriteError, match=r"^no space left on device writing .*tb; no checkpoint was written"):
        _run(tmp_path, "tb", tiny + ["run.iterations=2"])


# ---- 4. --config and --run-dir with --resume ----------------------------------------------------

@pytest.mark.parametrize("flags, named", [(["--config", "state"], "--config"), (["--run-dir", "elsewhere"], "--run-dir"),
                                          (["--config", "cpu", "--run-dir", "x"], "--config and --run-dir")])
def test_resume_refuses_config_and_run_dir(tmp_path: Path, tiny: list[str], capsys, flags, named) -> None:
    """Both were silently ignored with --resume (issue)."""
    run = _run(tmp_path, "done", tiny + ["run.iterations=1"])
    assert main(["train", "--resume", str(run), *flags]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"dronerace: error: {named} cannot be given with --resume") and err.count("\n") == 1
    with pytest.raises(DroneraceError, match="--run-dir cannot be given with --resume"):
        train("state", [], resume=run, run_dir=tmp_path / "elsewhere", env_factory=fake_factory())
    assert not (tmp_path / "elsewhere").exists()


# ---- 5. a refused start leaves no lock or directory ---------------------------------------------

def test_a_refused_start_leaves_no_run_directory_or_lock(tmp_path: Path, tiny: list[str]) -> None:
    """A config error after the run directory was made left runs/<name>/.lock behind (issue)."""
    with pytest.raises(ConfigError, match=r"ppo.gamma: 1.5 is out of range"):
        _run(tmp_path, "bad", tiny + ["ppo.gamma=1.5"])
    assert not (tmp_path / "bad").exists()

    def broken(cfg, num_envs, device, seed):
        raise DroneraceError("the env cannot be built")

    with pytest.raises(DroneraceError, match="the env cannot be built"):  # a new run that never got a checkpoint
        train("state", tiny, run_dir=tmp_path / "new" / "run", env_factory=broken)
    assert not (tmp_path / "new" / "run").exists()
    mine = tmp_path / "mine"  # a directory the user made, with content: kept, only the lock goes
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    with pytest.raises(DroneraceError, match="the env cannot be built"):
        train("state", tiny, run_dir=mine, env_factory=broken)
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    (tmp_path / "empty").mkdir()  # an empty directory the user made stays
    with pytest.raises(DroneraceError, match="the env cannot be built"):
        train("state", tiny, run_dir=tmp_path / "empty", env_factory=broken)
    assert (tmp_path / "empty").is_dir() and not any((tmp_path / "empty").iterdir())


def test_a_lock_held_by_another_process_is_never_removed(tmp_path: Path, tiny: list[str]) -> None:
    busy = tmp_path / "busy"
    busy.mkdir()
    with (busy / ".lock").open("a") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(DroneraceError, match="another training process is using this run directory"):
            _run(tmp_path, "busy", tiny)
        assert (busy / ".lock").is_file()
    run = _run(tmp_path, "ok", tiny + ["run.iterations=1"])  # a run that has checkpoints keeps its lock file
    assert (run / ".lock").is_file()
    with pytest.raises(DroneraceError, match="already holds checkpoints"):
        _run(tmp_path, "ok", tiny)
    assert (run / ".lock").is_file()


# ---- 6. damaged run files -----------------------------------------------------------------------

@pytest.mark.parametrize("line, problem", [
    ('[1, 2]', "a JSON list, not an object"),
    ('{"iteration": "2", "wall_s": 1.0}', "no iteration number"),
    ('{"iteration": 2}', "no wall_s number"),
    ('{"iteration": 2, "wa', "not JSON"),
    ("\udcff\udcfe", "not JSON"),
])
def test_a_damaged_progress_file_is_a_clear_error_on_resume(tmp_path: Path, tiny: list[str], line: str,
                                                            problem: str) -> None:
    run = _run(tmp_path, "p", tiny + ["run.iterations=2"])
    lines = (run / "progress.jsonl").read_text().splitlines()
    damaged = "\n".join([lines[0], line, lines[1]]) + "\n"
    (run / "progress.jsonl").write_bytes(damaged.encode("utf-8", "surrogateescape"))
    with pytest.raises(DroneraceError, match=rf"progress.jsonl: line 2 is not a progress line \({problem}"):
        train("state", ["run.iterations=3"], resume=run, env_factory=fake_factory())
    assert [p.name for p in list_checkpoints(run)] == ["model_000002.pt"]  # nothing written
    assert len(json.loads((run / "meta.json").read_text())["starts"]) == 1


@pytest.mark.parametrize("content", ['{"starts": [', "[]", '{"starts": 3}', "\udcff"])
def test_a_damaged_meta_file_is_moved_aside(tmp_path: Path, tiny: list[str], capsys, content: str) -> None:
    run = _run(tmp_path, "m", tiny + ["run.iterations=1"])
    (run / "meta.json").write_bytes(content.encode("utf-8", "surrogateescape"))
    train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    assert "meta.json was damaged" in capsys.readouterr().err
    assert (run / "meta.json.damaged").read_bytes() == content.encode("utf-8", "surrogateescape")
    assert [s["iteration"] for s in json.loads((run / "meta.json").read_text())["starts"]] == [1]
    assert load_checkpoint(list_checkpoints(run)[-1])["iter"] == 2


@pytest.mark.parametrize("content, message", [("", "config.yaml: empty"), ("{}\n", "config.yaml: empty"),
                                              ("- 1\n", "config.yaml: top level must be a mapping")])
def test_an_empty_or_non_mapping_config_is_refused_on_resume(tmp_path: Path, tiny: list[str], content: str,
                                                             message: str) -> None:
    """An empty config.yaml resumed as all defaults (issue)."""
    run = _run(tmp_path, "c", tiny + ["run.iterations=1"])
    (run / "config.yaml").write_text(content)
    with pytest.raises(ConfigError, match=message):
        train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    assert (run / "config.yaml").read_text() == content and len(list_checkpoints(run)) == 1


# ---- 7. config.yaml reads back as it was written ------------------------------------------------

def test_a_string_that_reads_as_a_number_survives_the_saved_config(tmp_path: Path, tiny: list[str]) -> None:
    """config.yaml was written with yaml.safe_dump, which leaves 1e5 unquoted; the project's loader
    reads it as a float, so the string field changed type on --resume (issue)."""
    run = _run(tmp_path, "s", tiny + ["run.iterations=1", "encoder.weights='1e5'"])
    assert "weights: '1e5'" in (run / "config.yaml").read_text()
    train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    assert load_checkpoint(list_checkpoints(run)[-1])["config"]["encoder"]["weights"] == "1e5"


# ---- 8. memory ----------------------------------------------------------------------------------

@pytest.mark.parametrize("overrides, what", [
    (["num_envs=1048576"], r"training with 1048576 envs x 160 steps needs about 17\d\.\d GiB"),
    (["env.camera.width=4096", "env.camera.height=4096"], r"training with 64 envs x 160 steps, 4096x4096 camera "
                                                           r"needs about 16\.0 GiB"),
])
def test_a_run_larger_than_the_memory_limit_is_refused_before_its_env_exists(
        tmp_path: Path, monkeypatch, capsys, overrides: list[str], what: str) -> None:
    """`train num_envs=1048576` (the allowed maximum) ended in an allocation traceback (issue)."""
    from dronerace.env import memory

    monkeypatch.setattr(memory, "machine_memory", lambda: 4 * 2**30)  # a 4 GiB machine: the limit is 3 GiB
    built = []
    monkeypatch.setattr(train_module, "make_env", lambda *a: built.append(a))
    preset = "state" if "num_envs=1048576" in overrides else "cpu"
    assert main(["train", "--config", preset, *overrides, "--run-dir", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and re.search(what, err), err
    assert "more than the limit of 3.0 GiB (75% of this machine's 4.0 GiB of RAM)" in err
    assert not built and not (tmp_path / "run").exists()


def test_a_resume_is_checked_too(tmp_path: Path, tiny: list[str], monkeypatch) -> None:
    from dronerace.env import memory

    run = _run(tmp_path, "r", tiny + ["run.iterations=1"])
    monkeypatch.setattr(memory, "machine_memory", lambda: 2**16)  # 64 KiB: less than 4 envs' rollout
    with pytest.raises(DroneraceError, match=r"training with 4 envs x 8 steps needs about 0 MiB of memory"):
        train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    assert [p.name for p in list_checkpoints(run)] == ["model_000001.pt"]


# ---- 9. found by the fuzzer (benchmarks/robustness.py) -----------------------------------------

DEEP_JSON = "[" * 100_000 + "]" * 100_000


def test_deeply_nested_json_in_the_run_files_is_a_clear_error(tmp_path: Path, tiny: list[str], capsys) -> None:
    """Found by the fuzzer: a progress.jsonl line or a meta.json nested 100,000 deep: RecursionError
    tracebacks on `train --resume`."""
    run = _run(tmp_path, "run", tiny + ["run.iterations=1"])
    good = (run / "progress.jsonl").read_text()
    (run / "progress.jsonl").write_text(DEEP_JSON + "\n" + good)
    with pytest.raises(DroneraceError, match=r"progress.jsonl: line 1 is not a progress line \(JSON nested too "
                                             r"deeply\)"):
        train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    (run / "progress.jsonl").write_text(good)
    (run / "meta.json").write_text(DEEP_JSON)
    train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())
    assert "meta.json was damaged (JSON nested too deeply)" in capsys.readouterr().err
    assert [p.name for p in list_checkpoints(run)][-1] == "model_000002.pt"


@pytest.mark.parametrize("edit", [lambda s: s.pop("generator_states"), lambda s: s.update(generator_states=[]),
                                  lambda s: s["optimizer_state_dict"].update(state=1)])
def test_a_damaged_training_state_is_a_clear_error_on_resume(tmp_path: Path, tiny: list[str], edit) -> None:
    """Found by the fuzzer: a checkpoint without generator_states (or with a list there): KeyError / TypeError
    tracebacks from `train --resume`."""
    run = _run(tmp_path, "run", tiny + ["run.iterations=1"])
    path = run / "checkpoints" / "model_000001.pt"
    state = torch.load(path, weights_only=True)
    edit(state)
    torch.save(state, path)
    with pytest.raises(DroneraceError, match=r"model_000001.pt: its training state is damaged and cannot resume"):
        train("state", ["run.iterations=2"], resume=run, env_factory=fake_factory())


def _warm_start_from_edited(tmp_path: Path, tiny: list[str], edit: Callable[[dict], None], name: str) -> Path:
    """One iteration warm-started from the packaged state policy's checkpoint after ``edit(state)``,
    saved as ``name``; returns the run directory (the call raises what the warm start refuses)."""
    from dronerace.learn.shipped import shipped_path

    state = load_checkpoint(shipped_path("state"))
    edit(state)
    bad = tmp_path / name
    torch.save(state, bad)
    run = tmp_path / "run"
    train("state", [*tiny, "run.iterations=1", f"policy.warm_start={bad}"], run_dir=run,
          env_factory=fake_factory(None))
    return run


def test_a_warm_start_with_nan_weights_is_refused_before_any_checkpoint(tmp_path: Path, tiny: list[str]) -> None:
    """Found by the fuzzer (benchmarks/robustness.py, checkpoint format): `train policy.warm_start=<a
    checkpoint with a NaN weight>` was refused only after the new run had saved a checkpoint holding
    the NaN (model_000000.pt), which a later --resume would have read."""
    def edit(state: dict) -> None:
        state["actor_state_dict"]["mlp.0.0.weight"][0, 0] = float("nan")

    with pytest.raises(DroneraceError, match=r"policy.warm_start: .*nan.pt: the policy's weights hold NaN or inf "
                                             r"\(1 of \d+ entries of mlp.0.0.weight\)"):
        _warm_start_from_edited(tmp_path, tiny, edit, "nan.pt")
    assert not list((tmp_path / "run").glob("checkpoints/*.pt"))


@pytest.mark.parametrize("normalizer", ["x", {"_mean": torch.zeros(3)}])
def test_a_warm_start_with_a_damaged_value_normalizer_is_a_clear_error(
        tmp_path: Path, tiny: list[str], normalizer) -> None:
    """Found by the fuzzer (benchmarks/robustness.py, checkpoint format, seed 2): a warm-start checkpoint
    whose value normalizer was a string ended in torch's "Expected state_dict to be dict-like" traceback;
    one with missing or misshapen entries in its RuntimeError."""
    with pytest.raises(DroneraceError, match=r"policy.warm_start: .*bad.pt: its value normalizer is damaged "
                                             r"\((TypeError|RuntimeError): "):
        _warm_start_from_edited(tmp_path, tiny, lambda state: state.update(value_normalizer_state_dict=normalizer),
                                "bad.pt")
    assert not list((tmp_path / "run").glob("checkpoints/*.pt"))


@pytest.mark.parametrize("first_layer", [torch.zeros(3), torch.tensor(1.0), None])
def test_a_warm_start_with_a_first_layer_of_another_rank_or_none_is_a_clear_error(
        tmp_path: Path, tiny: list[str], first_layer) -> None:
    """Found by the fuzzer (checkpoint format, seed 2): a warm-start checkpoint whose first-layer
    weight was replaced by a tensor of another rank ended in an IndexError traceback."""
    from dronerace.learn.warm_start import FIRST_LAYER

    def edit(state: dict) -> None:
        if first_layer is None:
            del state["actor_state_dict"][FIRST_LAYER]
        else:
            state["actor_state_dict"][FIRST_LAYER] = first_layer

    message = r"not \(units, inputs\)" if first_layer is not None else r"has the layers .* the new policy"
    with pytest.raises(DroneraceError, match=message):
        _warm_start_from_edited(tmp_path, tiny, edit, "bad.pt")
