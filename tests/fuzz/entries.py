"""The project's real entry points as the fuzz worker calls them, with the post-checks of each.

Every entry takes ``(case, where)`` (``where``: the case folder, the working directory is
``where/out``) and returns an :class:`~fuzz.harness.Outcome`; a DroneraceError, argparse's usage
exit and any other exception are turned into outcomes by the harness. Only public functions
that older checkouts also have are called (the CLI's ``main``, ``load_track``, ``load_env_cfg``,
``load_train_cfg``, ``resolve_policy``, ``checkpoint_env_cfg``, the Gymnasium classes).
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from fuzz import rules
from fuzz.harness import Case, Outcome

TINY_TRACK = """name: tiny
suite: [obstacles]
waypoints:
  - {position: [0, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: false}
  - {position: [5, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: true}
  - {position: [10, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: true}
obstacles:
  - {shape: box, position: [5, 4, 1.5], size: [1, 1, 1]}
"""
"""Two gates 5 m apart and a box beside the path: an evaluation of it takes seconds."""
TINY_TRAIN = ["num_envs=4", "ppo.num_steps_per_env=8", "ppo.minibatch_size=16", "ppo.num_learning_epochs=1",
              "run.progress_bar=false", "env.sim.compile=false"]
"""Overrides that make one PPO iteration of the state preset take a fraction of a second."""


def load_track(case: Case, where: Path) -> Outcome:
    """``load_track`` and ``to_world``; an accepted track must keep the schema of docs/tracks.md, and
    a respelled copy of a shipped track must load as that track."""
    from dronerace.world.tracks import load_track as load

    spec = load(where / case.args["file"])
    spec.to_world(1)
    broken = rules.track_rules(spec)
    if "same_as" in case.args:
        broken += rules.same_track(spec, load(where / case.args["same_as"]))
    return Outcome("accepted", broken=broken)


def env_config(case: Case, where: Path) -> Outcome:
    """``load_env_cfg`` of a preset file (or name) and overrides; the result keeps every bound."""
    from dronerace.env.config import load_env_cfg

    preset = str(where / case.args["file"]) if "file" in case.args else case.args["preset"]
    cfg = load_env_cfg(preset, list(case.args.get("overrides", [])))
    broken = rules.cfg_rules(cfg)
    if "same_as" in case.args and cfg != load_env_cfg(str(where / case.args["same_as"])):
        broken.append("a respelled preset loads as the original")
    return Outcome("accepted", broken=broken)


def train_config(case: Case, where: Path) -> Outcome:
    """``load_train_cfg`` of a preset file (or name) and overrides; the result keeps every bound."""
    from dronerace.learn.config import load_train_cfg

    preset = str(where / case.args["file"]) if "file" in case.args else case.args["preset"]
    cfg = load_train_cfg(preset, list(case.args.get("overrides", [])))
    broken = rules.cfg_rules(cfg)
    if "same_as" in case.args and cfg != load_train_cfg(str(where / case.args["same_as"])):
        broken.append("a respelled preset loads as the original")
    return Outcome("accepted", broken=broken)


def policy(case: Case, where: Path) -> Outcome:
    """A checkpoint as eval loads it: ``checkpoint_env_cfg`` (its env config) and ``resolve_policy``."""
    from dronerace.evaluate.policies import checkpoint_env_cfg, resolve_policy

    spec = str(where / case.args["file"])
    checkpoint_env_cfg(spec)
    resolve_policy(spec, None, "cpu")
    return Outcome("accepted")


def cli(case: Case, where: Path) -> Outcome:
    """``dronerace.cli.main(argv)``: exit 0 accepted, 2 refused, anything else an error; with the
    post-checks the case asks for: ``new_run`` (a new run's folder), ``run`` (a resumed one),
    ``replay_file`` (the file an accepted ``replay`` drew), ``interrupt`` (SIGINT times)."""
    from dronerace.cli import main

    argv = list(case.args["argv"])
    new_run = where / case.args["new_run"] if "new_run" in case.args else None
    existed = new_run is not None and new_run.exists()
    interrupt = case.args.get("interrupt")
    resumed = where / case.args["run"] if "run" in case.args else None
    kept = _run_files(resumed) if resumed is not None else {}
    starts = _starts(resumed) if resumed is not None else 0
    rc = _interrupted(main, argv, interrupt) if interrupt else main(argv)
    broken: list[str] = _grad_mode_rule()
    run = new_run if new_run is not None else resumed
    if run is not None:
        broken += _run_rules(run, rc, kept)
    if resumed is not None and rc == 2:
        changed = sorted(k for k, v in _run_files(resumed).items() if kept.get(k) != v)
        if _starts(resumed) > starts:  # it trained, then failed (diverged): its log and config may change
            changed = [k for k in changed if k in kept and k.startswith("checkpoints/")]
            if changed:
                broken.append(f"a failed resume never rewrites a checkpoint it had (changed: {', '.join(changed[:4])})")
        elif changed:
            broken.append(f"a refused resume leaves the run's files as they were (changed: {', '.join(changed[:4])})")
    if "replay_file" in case.args and rc == 0:
        broken += rules.replay_rules(where / case.args["replay_file"])
    if new_run is not None and rc == 2 and not existed:
        broken += _refused_start_rules(new_run)
    if rc == 0:
        return Outcome("accepted", broken=broken)
    if rc == 2:
        return Outcome("refused", "", broken)
    if rc == 130 and interrupt:
        return Outcome("accepted", broken=broken)
    return Outcome("error", f"exit status {rc}")


def _grad_mode_rule() -> list[str]:
    """A command leaves the process's torch grad mode on, as every case starts (a Ctrl-C inside an
    interrupted ``no_grad`` entry once left it off, and every later case of the same process failed
    in its update: one defect counted as a thousand). Restored here, so that cases stay independent."""
    import torch

    if torch.is_grad_enabled() and not torch.is_inference_mode_enabled():
        return []
    torch.set_grad_enabled(True)
    inference = torch.is_inference_mode_enabled()
    return ["the command left torch's grad mode off" + (" (inference mode on: not restorable, later cases "
                                                         "of this process may fail)" if inference else "")]


def _refused_start_rules(run: Path) -> list[str]:
    """docs/learning.md: a new run refused before its first checkpoint removes the ``.lock`` it made,
    and the directory it made when nothing else is in it."""
    if not run.is_dir() or list((run / "checkpoints").glob("model_*.pt")):
        return []
    left = sorted(p.name for p in run.iterdir())
    if ".lock" in left or not left:
        return [f"a refused train leaves no lock and no empty run directory (left: {left})"]
    return []


def _run_files(run: Path) -> dict[str, bytes]:
    """The files of a run directory that a refused resume must leave alone (not meta.json, which a
    resume moves aside when it is damaged, nor the lock)."""
    if not run.is_dir():
        return {}
    return {str(p.relative_to(run)): p.read_bytes() for p in run.rglob("*")
            if p.is_file() and p.name != ".lock" and not p.name.startswith("meta.json") and "tb" not in p.parts}


def _starts(run: Path) -> int:
    """How many times a run directory's training started (its meta.json's ``starts``; 0 if unreadable)."""
    import json

    try:
        return len(json.loads((run / "meta.json").read_text())["starts"])
    except (OSError, ValueError, KeyError, TypeError, RecursionError):  # the fuzzer damages meta.json too
        return 0


def _run_rules(run: Path, rc: int, kept: dict[str, bytes]) -> list[str]:
    """docs/learning.md: every checkpoint a run writes is finite (also the "last finite" one of a
    diverged run), and an interrupted run saved its last completed iteration. ``kept``: the run's
    files before (a checkpoint that was there and is unchanged was not written)."""
    import json

    import torch

    broken = []
    checkpoints = sorted((run / "checkpoints").glob("model_*.pt")) if (run / "checkpoints").is_dir() else []
    written = [p for p in checkpoints if kept.get(str(p.relative_to(run))) != p.read_bytes()]
    if written and written[-1] == checkpoints[-1]:
        try:
            state = torch.load(checkpoints[-1], weights_only=True)
        except Exception as exc:  # noqa: BLE001  (a checkpoint the run wrote must load)
            return [f"{checkpoints[-1].name} loads ({type(exc).__name__})"]
        bad = rules.nonfinite_tensors({k: v for k, v in state.items() if k != "config"})
        if bad:
            broken.append(f"a saved checkpoint is finite ({checkpoints[-1].name}: {', '.join(bad[:3])})")
    if rc == 130 and (run / "progress.jsonl").is_file():
        logged = [ln for ln in (run / "progress.jsonl").read_text(errors="replace").splitlines() if ln.strip()]
        try:
            last = json.loads(logged[-1])["iteration"] if logged else 0
        except (ValueError, KeyError, TypeError):
            last = 0
        saved = max((int(p.stem.split("_")[1]) for p in checkpoints), default=-1)
        if last and saved < last - 1:
            broken.append(f"an interrupted run saves its last iteration (logged {last}, newest checkpoint {saved})")
    return broken


SENDER = """import os, signal, sys, time
pid, times = int(sys.argv[1]), [float(t) for t in sys.argv[2:]]
sys.stdin.read(1)
start = time.monotonic()
for t in times:
    time.sleep(max(start + t - time.monotonic(), 0.0))
    os.kill(pid, signal.SIGINT)
"""
"""A process that sends SIGINTs at given times after it reads a byte (as a terminal's Ctrl-C comes:
from outside, at any moment, not when this process's threads get the GIL)."""


def given_back(exc: KeyboardInterrupt) -> bool:
    """Whether ``exc`` was raised by the caller's own SIGINT handler once ``dronerace.cli.main`` had
    given it back (its last act, ``_give_back``): that Ctrl-C is the caller's, not one that escaped
    the command."""
    tb = exc.__traceback__
    while tb is not None:
        code = tb.tb_frame.f_code
        if code.co_name == "_give_back" and code.co_filename.endswith(os.path.join("dronerace", "cli.py")):
            return True
        tb = tb.tb_next
    return False


def _interrupted(main: Callable[[list[str]], int], argv: list[str], times: list[float]) -> int:
    """``main(argv)`` with SIGINTs sent to this process at ``times`` s after the start."""
    import subprocess
    import sys

    sender = subprocess.Popen([sys.executable, "-c", SENDER, str(os.getpid()), *map(str, times)],
                              stdin=subprocess.PIPE)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        assert sender.stdin is not None
        sender.stdin.write(b"g")
        sender.stdin.close()
        rc = main(argv)
    except KeyboardInterrupt as exc:
        if not given_back(exc):
            raise
        rc = 130  # main's status is lost with it: judged as an interrupted run (the stricter rules)
    finally:
        while True:  # block SIGINT first: a signal handled inside this block would skip the rest of it
            try:
                signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
                break
            except KeyboardInterrupt:
                continue
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        sender.kill()
        sender.wait()
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # one still pending is ignored now
    return rc


_GYM: dict[str, Any] = {}


def gym(case: Case, where: Path) -> Outcome:
    """Gymnasium: ``RacingGymEnv.reset(seed=...)`` and ``step(action)``, ``RacingVectorEnv(num_envs)``;
    docs/gymnasium.md: a seed is None or an int in [0, 2^62], an action real numbers of shape (4,)."""
    from dronerace.env.config import load_env_cfg
    from dronerace.env.gym_adapter import RacingGymEnv
    from dronerace.env.gym_vector import RacingVectorEnv

    if "env" not in _GYM:
        _GYM["cfg"] = load_env_cfg("state")
        _GYM["env"] = RacingGymEnv(_GYM["cfg"])
        _GYM["env"].reset(seed=0)
    env = _GYM["env"]
    op, value = case.args["op"], materialize(case.args["value"])
    if op == "reset":
        env.reset(seed=value)
        ok = value is None or (isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
                               and 0 <= int(value) <= rules.MAX_SEED)
        return Outcome("accepted", broken=[] if ok else [f"reset(seed={rules._short(value)}) is refused"])
    if op == "step":
        env.reset(seed=0)
        env.step(value)
        return Outcome("accepted", broken=_action_rules(value))
    RacingVectorEnv(_GYM["cfg"], value).close()
    return Outcome("accepted")


def _action_rules(action: Any) -> list[str]:
    import torch

    if getattr(action, "layout", torch.strided) != torch.strided or hasattr(action, "toarray"):
        return ["a sparse action is refused"]
    try:
        raw = np.asarray(action)
    except Exception:  # noqa: BLE001  (what numpy cannot read is no array of numbers)
        return ["an action numpy cannot read is refused"]
    if raw.dtype.kind not in "fiu":
        return [f"an action of {raw.dtype} (not real numbers) is refused"]
    if raw.shape != (4,):
        return [f"an action of shape {raw.shape} is refused"]
    return []


def materialize(spec: Any) -> Any:
    """A value the parent described (it cannot pickle a sparse tensor or a bytes subclass safely)."""
    if not (isinstance(spec, tuple) and spec and spec[0] == "make"):
        return spec
    import torch

    kind, arg = spec[1], spec[2]
    if kind == "ndarray":
        values, dtype = arg
        return np.asarray(values, dtype=dtype)
    if kind == "tensor":
        return torch.tensor(arg)
    if kind == "sparse":
        return torch.tensor(arg).to_sparse()
    if kind == "npint":
        return np.int64(arg) if -(2**63) <= arg < 2**63 else np.uint64(arg)
    if kind == "npbool":
        return np.bool_(arg)
    if kind == "object":
        return object()
    raise ValueError(f"unknown value kind {kind}")


ENTRIES: dict[str, Callable[[Case, Path], Outcome]] = {
    "load_track": load_track, "env_config": env_config, "train_config": train_config, "policy": policy,
    "cli": cli, "gym": gym,
}


def make_templates(root: Path) -> dict[str, Any]:
    """Valid inputs made by the project under test, which the generators mutate: a tiny track, a
    one-iteration run directory (its checkpoint), a recorded replay; and the shipped tracks and
    presets."""
    import contextlib
    import io

    from dronerace.cfg import data_path
    from dronerace.cli import main

    out = root / "templates"
    out.mkdir(parents=True, exist_ok=True)
    (out / "tiny.yaml").write_text(TINY_TRACK)
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        if not (out / "run" / "checkpoints").is_dir():
            assert main(["train", "--config", "state", "--run-dir", str(out / "run"), *TINY_TRAIN,
                         "run.iterations=1", "run.save_interval=1"]) == 0
        if not (out / "eval" / "replays").is_dir():
            assert main(["eval", "--policy", "scripted", "--quick", "--episodes", "1", "--track",
                         str(out / "tiny.yaml"), "--out", str(out / "eval"), "--record", "1"]) == 0
    run = {str(p.relative_to(out / "run")): p.read_bytes() for p in (out / "run").rglob("*")
           if p.is_file() and p.name != ".lock"}
    replay = next((out / "eval" / "replays").glob("*.npz"))

    def texts(*parts: str) -> dict[str, str]:
        return {p.stem: p.read_text() for p in sorted(data_path(*parts).glob("*.yaml"))}

    return {"tiny_track": TINY_TRACK, "tracks": texts("tracks"), "env_presets": texts("configs", "env"),
            "train_presets": texts("configs", "train"), "run": run, "replay": (replay.name, replay.read_bytes())}
