"""A training run's directory: its layout, its lock, its logs and the config a resume reads back.

Layout (default ``runs/<config>-<YYYYmmdd-HHMMSS>``, :func:`default_run_dir`)::

    config.yaml          the resolved TrainCfg (env included); a resume reads it back
    meta.json            seed, device, git commit, package versions, start times (one entry per start)
    progress.jsonl       one JSON line of scalars per iteration (the TensorBoard scalars, greppable)
    tb/                  TensorBoard event files
    checkpoints/model_<it>.pt   every run.save_interval iterations and at exit (atomic writes)
    .lock                held (flock) by the process training in the directory; a second one is refused

config.yaml and meta.json are replaced atomically and a progress line is appended whole or not at
all, so a full disk or a kill never leaves them corrupt; a failed write is a clear error that keeps
the last good checkpoint. A start that is refused (or fails) before its first checkpoint removes
the ``.lock`` it created, and the directory if it created it and nothing else is in it.

The training session (:mod:`dronerace.learn.train`) decides who writes: torchrun's rank 0 takes the
lock and keeps the :class:`RunLog`, the other ranks share the run.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import subprocess
import sys
import threading
import time
from importlib import metadata
from pathlib import Path

from dronerace.atomic import append_line, write_atomic, write_error
from dronerace.cfg import clip, dump_yaml, parse_overrides, to_dict
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.checkpoint import list_checkpoints
from dronerace.learn.config import TrainCfg, preset_path, train_cfg_from_dict
from dronerace.learn.runner import IterationStats

LOCK_FILE = ".lock"
"""Held (flock, exclusive) by the training process of a run directory while it runs."""
RESUMABLE_RUN_FIELDS = ("iterations", "save_interval", "keep_checkpoints", "progress_bar", "torch_threads")
"""The only settings a ``--resume`` may change: where the run stops, how it saves and reports."""


def default_run_dir(config: str) -> Path:
    """``runs/<preset or YAML stem>-<YYYYmmdd-HHMMSS>``, relative to the working directory."""
    name = preset_path(config).stem
    return Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"


def load_run_cfg(run_dir: Path, overrides: list[str]) -> TrainCfg:
    """The saved config of a run directory (the caller checked that it has one) plus the allowed overrides.

    Raises:
        ConfigError: config.yaml is empty, not a mapping or not valid (never read as the defaults).
    """
    path = run_dir / "config.yaml"
    from dronerace.cfg import load_yaml

    saved = load_yaml(path)  # refuses invalid YAML and a top level other than a mapping
    if not saved:
        raise ConfigError(f"{path}: empty; a run's config.yaml holds its whole resolved config, so the run "
                          "cannot resume without it (restore the file, or start a new run from its checkpoint "
                          "with policy.warm_start=CHECKPOINT)")
    changes = parse_overrides(overrides)
    fixed = [k for k in _flat_keys(changes) if k not in {f"run.{f}" for f in RESUMABLE_RUN_FIELDS}]
    if fixed:
        raise DroneraceError(
            f"--resume {run_dir}: {', '.join(fixed)} cannot change on a resume (the checkpoint restores the "
            f"models, optimizer, learning rate and generators, and the run must stay one recipe); only "
            f"run.{{{','.join(RESUMABLE_RUN_FIELDS)}}} apply. To change the recipe, start a new run from the "
            f"checkpoint with policy.warm_start=CHECKPOINT")
    return train_cfg_from_dict(saved, str(path), changes)


@contextlib.contextmanager
def run_lock(run_dir: Path):
    """Exclusive lock on a run directory, held while the block runs (taken by rank 0 only: torchrun's
    other ranks share the run).

    When the block raises and the directory holds no checkpoint (a refused or failed start), the lock
    file is removed if this call created it (while still holding it: never another process's lock),
    and then the directory if this call created it and it is empty.

    Raises:
        DroneraceError: another process trains in ``run_dir``.
    """
    lock = run_dir / LOCK_FILE
    made_dir = not run_dir.exists()
    try:
        run_dir.mkdir(parents=True, exist_ok=True)
        try:
            fd, made_lock = os.open(lock, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_EXCL, 0o644), True
        except FileExistsError:
            fd, made_lock = os.open(lock, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644), False
        handle = os.fdopen(fd, "a")
    except OSError as e:
        raise DroneraceError(f"{run_dir}: cannot use the run directory ({e.strerror or e})") from None
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            made_lock = False  # another process's: never ours to remove
            raise DroneraceError(f"{run_dir}: another training process is using this run directory "
                                 f"(it holds {lock}); wait for it or stop it first") from None
        yield
    except BaseException:
        if made_lock and not list_checkpoints(run_dir):
            _remove_own_lock(lock, handle, run_dir if made_dir else None)
        raise
    finally:
        handle.close()  # releases the lock


def progress_lines(path: Path) -> list[dict]:
    """Parsed progress lines (none when there is no file); a last line cut short by a kill (it has no
    newline) is skipped.

    Raises:
        DroneraceError: any other line is not a progress line (damaged file).
    """
    if not path.is_file():
        return []
    try:
        *lines, last = path.read_bytes().split(b"\n")
    except OSError as exc:
        raise DroneraceError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    out = []
    for number, raw in enumerate(lines, 1):
        line, problem = _progress_line(raw)
        if problem:
            raise DroneraceError(f"{path}: line {number} is not a progress line ({problem}); the file is damaged: "
                                 "remove that line (or the file, which only logs) and start again")
        if line is not None:
            out.append(line)
    if last.strip():
        line, _ = _progress_line(last)  # damaged: cut short by a kill, so it is skipped
        if line is not None:
            out.append(line)
    return out


class RunLog:
    """config.yaml + meta.json once, TensorBoard + progress.jsonl per iteration (rank 0 only)."""

    def __init__(self, run_dir: Path, cfg: TrainCfg, device: str, start_it: int) -> None:
        from torch.utils.tensorboard import SummaryWriter

        self.progress = run_dir / "progress.jsonl"
        kept = _kept_progress(self.progress, start_it)  # read (and checked) before anything is written
        write_atomic(run_dir / "config.yaml", dump_yaml(to_dict(cfg)))
        meta_path = run_dir / "meta.json"
        meta = _read_meta(meta_path)
        meta["starts"].append({"time": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "iteration": start_it,
                               "seed": cfg.run.seed, "device": device, "git_commit": _git_commit(),
                               "command": sys.argv, "versions": _versions()})
        write_atomic(meta_path, json.dumps(meta, indent=2) + "\n")
        if kept is not None:
            write_atomic(self.progress, "".join(json.dumps(ln) + "\n" for ln in kept))
        self.tb = run_dir / "tb"
        self._thread_hook = threading.excepthook
        threading.excepthook = self._thread_error
        try:
            self.writer = SummaryWriter(log_dir=str(self.tb), purge_step=start_it + 1, flush_secs=30)
        except OSError as exc:
            threading.excepthook = self._thread_hook
            raise write_error(self.tb, exc) from None
        self.t0 = time.perf_counter()
        self.elapsed0 = float(kept[-1]["wall_s"]) if kept else 0.0

    def write(self, it: int, stats: IterationStats, mean_std: float) -> None:
        """Iteration ``it``'s scalars: one progress line, then the TensorBoard scalars."""
        total = stats.collect_time + stats.learn_time
        scalars = {f"Loss/{k}": v for k, v in stats.losses.items()} | stats.episodes | {
            "Policy/mean_std": mean_std, "Perf/samples_per_s": stats.samples / total,
            "Perf/collection_time": stats.collect_time, "Perf/learning_time": stats.learn_time}
        line = {"iteration": it, "wall_s": self.elapsed0 + time.perf_counter() - self.t0} | scalars
        append_line(self.progress, json.dumps(line) + "\n")
        try:  # the event writer's thread raises a failed write (OSError) at the next call
            for key, value in scalars.items():
                self.writer.add_scalar(key, value, it)
        except OSError as exc:
            raise write_error(self.tb, exc) from None

    def close(self, quiet: bool = False) -> None:
        """Flush and close TensorBoard; ``quiet``: ignore a failed write (an error is already in flight)."""
        try:
            self.writer.close()
        except OSError as exc:
            if not quiet:
                raise write_error(self.tb, exc) from None
        finally:
            threading.excepthook = self._thread_hook

    def _thread_error(self, args: threading.ExceptHookArgs) -> None:
        """No traceback for a failed write of TensorBoard's event thread: it hands the OSError on to
        the next ``add_scalar`` or ``close``, which report it (one line); anything else as before."""
        if type(args.thread).__name__ == "_AsyncWriterThread" and issubclass(args.exc_type, OSError):
            return
        self._thread_hook(args)


def _flat_keys(tree: dict, prefix: str = "") -> list[str]:
    """Dotted keys of the leaves of a nested override dict."""
    return [k for key, value in tree.items() for k in
            (_flat_keys(value, f"{prefix}{key}.") if isinstance(value, dict) else [f"{prefix}{key}"])]


def _remove_own_lock(lock: Path, handle, run_dir: Path | None) -> None:
    """Unlink ``lock`` if it is still the file ``handle`` holds locked, then remove ``run_dir`` (when
    given) if that left it empty. Best effort: a failure leaves them."""
    with contextlib.suppress(OSError):
        if os.path.samestat(os.fstat(handle.fileno()), os.stat(lock)):
            lock.unlink()
        if run_dir is not None:
            run_dir.rmdir()  # only an empty directory


def _kept_progress(path: Path, start_it: int) -> list[dict] | None:
    """The progress lines a start keeps: those up to ``start_it`` (later ones were left by a run killed
    after its last checkpoint); None when there is no file. A new run (``start_it`` 0) keeps none and
    does not read the file."""
    if not path.is_file():
        return None
    return [ln for ln in progress_lines(path) if ln["iteration"] <= start_it] if start_it else []


def _progress_line(raw: bytes) -> tuple[dict | None, str]:
    """A progress line parsed, or what is wrong with it; (None, '') for a blank line."""
    if not raw.strip():
        return None, ""
    try:
        line = json.loads(raw)
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
        return None, f"not JSON: {clip(str(exc), 200)}"
    except RecursionError:
        return None, "JSON nested too deeply"
    if not isinstance(line, dict):
        return None, f"a JSON {type(line).__name__}, not an object"
    for key, kinds in (("iteration", int), ("wall_s", (int, float))):
        if isinstance(line.get(key), bool) or not isinstance(line.get(key), kinds):
            return None, f"no {key} number"
    return line, ""


def _read_meta(path: Path) -> dict:
    """meta.json's content, or a new one (``{"starts": []}``) when there is none; a damaged one
    (not JSON, or no list of starts) is moved aside to ``meta.json.damaged[.N]`` with a warning, since
    it only records the starts."""
    if not path.is_file():
        return {"starts": []}
    try:
        meta = json.loads(path.read_bytes())
        problem = "" if isinstance(meta, dict) and isinstance(meta.get("starts"), list) else "no list of starts"
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
        problem = f"not JSON: {clip(str(exc), 200)}"
    except RecursionError:
        problem = "JSON nested too deeply"
    except OSError as exc:
        problem = f"unreadable: {exc.strerror or exc}"
    if not problem:
        return meta
    aside = path.with_name(path.name + ".damaged")
    n = 1
    while aside.exists():
        n += 1
        aside = path.with_name(f"{path.name}.damaged.{n}")
    try:
        os.replace(path, aside)
    except OSError as exc:
        raise DroneraceError(f"{path}: damaged ({problem}) and cannot be moved aside ({exc.strerror or exc})") from None
    print(f"dronerace: warning: {path} was damaged ({problem}); moved it to {aside.name} and started a new one",
          file=sys.stderr)
    return {"starts": []}


def _git_commit() -> str | None:
    """The commit the package's source is checked out at; None outside a git checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True,
                             text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def _versions() -> dict[str, str]:
    """Python's and the installed versions of the packages a run depends on."""
    out = {"python": sys.version.split()[0]}
    for pkg in ("dronerace", "torch", "rsl-rl-lib", "warp-lang", "tensordict"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            pass
    return out
