"""Run one fuzz case in a sandboxed worker process and judge it.

The parent (hypothesis, in benchmarks/robustness.py or the test suite) sends :class:`Case` objects
to a worker process (``multiprocessing`` spawn: a fresh interpreter that imports the project under
test, which may be an older checkout on ``PYTHONPATH``). For each case the worker

1. writes the case's input files into ``ROOT/case/in`` and makes ``ROOT/case/out`` its working
   directory; ``ROOT/canary`` holds files no case may touch;
2. records every file under ``ROOT`` (size, mtime) and hashes the inputs;
3. caps its address space at its current size + :data:`MEMORY_HEADROOM` (``RLIMIT_AS``), and the
   size of any file it writes (``RLIMIT_FSIZE``; a small one simulates a full disk), and sends
   stdout and stderr (file descriptors 1 and 2) into pipes whose drain threads count the bytes;
4. calls the entry point (:mod:`fuzz.entries`) and judges the result (:func:`judge`).

The parent kills a worker that runs a case for longer than 6 x the case's time bound in wall time
(the verdict is ``timeout``) or dies, and starts a new one.
"""

from __future__ import annotations

import contextlib
import hashlib
import multiprocessing
import os
import resource
import shutil
import signal
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

MEMORY_HEADROOM = 2 * 2**30
"""Bytes of address space a case may add (the issue's bound: no case over 2 GB)."""
FILE_LIMIT = 256 * 2**20
"""Largest file a case may write (a replay page of a 64 MiB file is about 100 MB)."""
MAX_MESSAGE = 2000
"""Most characters of an error message."""
MAX_OUTPUT = 2**20
"""Most bytes a case may print to stdout and stderr together (a YAML alias tree once printed 2.1 GB)."""
KEEP = 16 * 2**10
"""Bytes kept of the head and of the tail of each output stream."""
MARKER = "pwned"
"""``ROOT/pwned``: a hostile pickle's payload creates it; it must never exist."""


@dataclass
class Case:
    """One generated input and how to feed it to the project."""

    format: str
    """the file format (or interface) under test: track, env_config, ..."""
    entry: str
    """the entry point: a key of :data:`fuzz.entries.ENTRIES`."""
    files: dict[str, bytes]
    """input files, relative to the case folder (``in/...``)."""
    args: dict[str, Any] = field(default_factory=dict)
    """the entry point's arguments (an argv, a file name, overrides, ...)."""
    must_refuse: tuple[str, ...] = ()
    """documented rules the input breaks for sure (the generator made it so)."""
    must_accept: bool = False
    """valid by construction: a refusal is a defect."""
    refusal_says: tuple[str, ...] = ()
    """a refusal's message must hold one of these (e.g. "unsafe" for a hostile pickle)."""
    writes: tuple[str, ...] = ("out",)
    """where the case may create or change files: paths relative to the case folder, each a file or
    a folder (its whole tree), or absolute paths a command line names."""
    yaml_inputs: tuple[str, ...] = ()
    """input files the YAML rules apply to (an accepted file must break none)."""
    yaml_texts: tuple[str, ...] = ()
    """override values the YAML rules apply to."""
    limit_s: float = 10.0
    """s: the time bound, in CPU seconds of the worker (wall time on a shared machine is mostly
    other processes' load); the parent kills a case after 6 x this in wall time."""
    file_limit: int = FILE_LIMIT
    """bytes: RLIMIT_FSIZE while the case runs (small: a full disk)."""
    notes: tuple[str, ...] = ()
    """how the input was made, for the report."""


@dataclass
class Outcome:
    """What an entry point did: ``accepted``, ``refused`` (a DroneraceError, argparse's usage exit),
    or ``error`` (anything else: the traceback); ``broken``: documented rules the result breaks."""

    status: str
    message: str = ""
    broken: list[str] = field(default_factory=list)


@dataclass
class Verdict:
    """The judged case: ``defects`` empty when the project behaved."""

    status: str
    defects: list[str]
    detail: str
    wall_s: float
    cpu_s: float = 0.0


# ------------------------------------------------------------------ the parent's side


class Runner:
    """A worker process that runs cases one at a time (restarted after a timeout or a crash)."""

    def __init__(self, root: Path) -> None:
        self.root = Path(root)
        self.proc: multiprocessing.process.BaseProcess | None = None
        self.conn: Connection | None = None
        self.restarts = 0

    def _start(self) -> None:
        ctx = multiprocessing.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=serve, args=(child, str(self.root)), daemon=True)
        self.proc.start()
        child.close()

    def call(self, kind: str, payload: Any, kill_s: float) -> tuple[str, Any]:
        """Send one request; ("ok", answer), ("timeout", None) or ("died", exit code)."""
        if self.proc is None or not self.proc.is_alive():
            self._start()
        assert self.conn is not None and self.proc is not None
        self.conn.send((kind, payload))
        try:
            if self.conn.poll(kill_s):
                return "ok", self.conn.recv()
            timed_out = True
        except (EOFError, OSError):  # the worker died
            timed_out = False
            self.proc.join(10)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        code = self.proc.exitcode
        self._reset()
        return ("timeout", None) if timed_out else ("died", code)

    def _reset(self) -> None:
        self.proc, self.conn = None, None
        self.restarts += 1

    def run(self, case: Case) -> Verdict:
        """Run and judge ``case``."""
        kill_s = 6 * case.limit_s + 30
        t0 = time.perf_counter()
        state, answer = self.call("case", case, kill_s)
        if state == "ok":
            if "memory" in answer.defects:  # the allocator may be left in a bad state
                self.close()
            return answer
        wall = time.perf_counter() - t0
        head = f"{case.format}/{case.entry} {' | '.join(case.notes)} args={_brief(case.args)}\n"
        if state == "timeout":
            return Verdict("error", ["timeout"], f"{head}killed after {wall:.0f} s (bound {case.limit_s:g} s)", wall)
        return Verdict("error", ["crash"], f"{head}the worker died (exit code {answer})", wall)

    def close(self) -> None:
        if self.proc is not None and self.proc.is_alive():
            with contextlib.suppress(OSError, BrokenPipeError):
                assert self.conn is not None
                self.conn.send(None)
            self.proc.join(10)
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join()
        self.proc, self.conn = None, None


# ------------------------------------------------------------------ the worker's side


def serve(conn: Connection, root: str) -> None:
    """The worker's loop: ("case", Case) -> Verdict, ("templates", None) -> template files."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C of the benchmark stops the parent only
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # over RLIMIT_FSIZE a write fails (EFBIG) instead
    import torch

    torch.set_num_threads(1)
    from fuzz import entries

    base = Path(root)
    while True:
        try:
            msg = conn.recv()
        except EOFError:
            return
        if msg is None:
            return
        kind, payload = msg
        if kind == "templates":
            conn.send(entries.make_templates(base))
        else:
            conn.send(execute(payload, base))


def execute(case: Case, root: Path) -> Verdict:
    """Run ``case`` in ``root/case`` and judge it."""
    from fuzz import entries

    where = root / "case"
    shutil.rmtree(where, ignore_errors=True)
    (where / "out").mkdir(parents=True)
    (where / "in").mkdir()
    for rel, data in case.files.items():
        path = where / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    _remove(root / MARKER)
    before = _tree(root)
    hashes = _hashes(where / "in")
    cwd = os.getcwd()
    os.chdir(where / "out")
    capture = _Capture()
    t0, cpu0 = time.perf_counter(), _cpu_s()
    try:
        with capture, _limits(case.file_limit):
            outcome = _call(entries.ENTRIES[case.entry], case, where)
    finally:
        os.chdir(cwd)
    wall, cpu = time.perf_counter() - t0, _cpu_s() - cpu0
    if outcome.status == "refused" and not outcome.message:
        outcome.message = capture.error_line()
    return judge(case, outcome, wall, cpu, capture, root, before, hashes)


def _cpu_s() -> float:
    """CPU seconds this process has used (user + system)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _call(fn: Any, case: Case, where: Path) -> Outcome:
    """``fn(case, where)`` with every exception turned into an :class:`Outcome`."""
    import torch

    from dronerace.errors import DroneraceError

    threads = torch.get_num_threads()
    try:
        return fn(case, where)
    except DroneraceError as exc:
        return Outcome("refused", str(exc))
    except SystemExit as exc:  # argparse: 2 is its usage error, 0 --help / --version
        return Outcome("refused" if exc.code == 2 else "accepted" if exc.code in (0, None) else "error",
                       "" if exc.code in (0, 2, None) else f"SystemExit({exc.code!r})")
    except BaseException as exc:  # noqa: BLE001  (anything else is the defect searched for)
        text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__, limit=-6))
        return Outcome("error", f"{type(exc).__name__}: {str(exc)[:500]}\n{text[-6000:]}")
    finally:
        torch.set_num_threads(threads)  # a config's run.torch_threads must not outlive its case


def judge(case: Case, outcome: Outcome, wall: float, cpu: float, capture: _Capture, root: Path,
          before: dict[str, tuple[int, int]], hashes: dict[str, str]) -> Verdict:
    """The oracle: (a) anything but a refusal or an acceptance, (b) an acceptance of what a
    documented rule refuses (and a refusal of what is valid by construction), (c) over the time
    bound (CPU seconds), an error message over :data:`MAX_MESSAGE` characters or output over :data:`MAX_OUTPUT`
    bytes, (d) a write outside the places the case may write, a changed input file, or a partial
    output file; and a hostile pickle's payload that ran."""
    from fuzz import rules

    defects, detail = [], []
    where = root / "case"
    if outcome.status == "error":
        memory = "MemoryError" in outcome.message or "can't allocate memory" in outcome.message
        defects.append("memory" if memory else "traceback")
        detail.append(outcome.message)
    if cpu > case.limit_s:
        defects.append("slow")
        detail.append(f"{cpu:.1f} CPU s ({wall:.1f} s wall), bound {case.limit_s:g} CPU s")
    if outcome.status == "refused" and len(outcome.message) > MAX_MESSAGE:
        defects.append("long message")
        detail.append(f"{len(outcome.message)} characters: {outcome.message[:300]}...")
    if capture.total > MAX_OUTPUT:
        defects.append("output flood")
        detail.append(f"{capture.total} bytes of output")
    broken = list(outcome.broken)
    if outcome.status == "accepted":
        broken += list(case.must_refuse)
        for rel in case.yaml_inputs:
            path = where / rel
            broken += (rules.yaml_rules(path.read_bytes()) or []) if path.is_file() else []
        for text in case.yaml_texts:
            broken += rules.yaml_rules(text) or []
    if broken:
        defects.append("silent accept" if outcome.status == "accepted" else "bad refusal")
        detail.append("; ".join(sorted(set(broken))))
    if outcome.status == "refused" and case.refusal_says and not any(w in outcome.message for w in case.refusal_says):
        defects.append("bad refusal")
        detail.append(f"the message names none of {case.refusal_says}: {outcome.message[:300]}")
    if outcome.status == "refused" and case.must_accept:
        defects.append("false refusal")
        detail.append(outcome.message[:600])
    after = _tree(root)
    allowed = [Path(os.path.normpath(root / "case" / w)) for w in case.writes]  # w may climb out: ../x
    changed = [p for p, v in after.items() if before.get(p) != v]
    outside = [p for p in changed if not _inside(root / p, allowed)]
    outside += [p for p in before if p not in after and not _inside(root / p, allowed)]
    if outside:
        defects.append("write outside")
        detail.append(", ".join(sorted(outside)[:5]))
    modified = [p for p, h in hashes.items() if _hash(where / "in" / p) != h and not _inside(where / "in" / p, allowed)]
    if modified:
        defects.append("input modified")
        detail.append(", ".join(modified[:5]))
    partial = [f"{p} ({why})" for p in changed if not p.endswith("/")
               and (why := _partial(root / p)) is not None]
    if partial:
        defects.append("partial output")
        detail.append(", ".join(partial[:5]))
    if (root / MARKER).exists():
        defects.append("code executed")
        detail.append(f"a pickle's payload created {root / MARKER}")
    head = f"{case.format}/{case.entry} {' | '.join(case.notes)} args={_brief(case.args)}"
    return Verdict(outcome.status, defects, head + ("\n" + "\n".join(detail) if detail else ""), wall, cpu)


def _remove(path: Path) -> None:
    """Remove a file or a folder tree, if there is one."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def _partial(path: Path) -> str | None:
    from fuzz import rules

    if path.name.startswith(".") and ".tmp" in path.name:
        return "a temporary file left behind"
    return rules.incomplete(path) if path.is_file() else None


def _brief(args: dict[str, Any]) -> str:
    text = repr(args)
    return text if len(text) <= 400 else text[:400] + "..."


def _inside(path: Path, allowed: list[Path]) -> bool:
    return any(path == a or a in path.parents for a in allowed)


def _tree(root: Path) -> dict[str, tuple[int, int]]:
    """Every file (size, mtime) and folder (a trailing ``/``) under ``root``, by relative path."""
    out: dict[str, tuple[int, int]] = {}
    for folder, dirs, files in os.walk(root):
        rel = os.path.relpath(folder, root)
        for d in dirs:
            out[os.path.normpath(os.path.join(rel, d)) + "/"] = (0, 0)
        for f in files:
            path = os.path.join(folder, f)
            with contextlib.suppress(OSError):
                st = os.lstat(path)
                out[os.path.normpath(os.path.join(rel, f))] = (st.st_size, st.st_mtime_ns)
    return out


def _hashes(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): _hash(p) for p in folder.rglob("*") if p.is_file()}


def _hash(path: Path) -> str:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return "missing"


@contextlib.contextmanager
def _limits(file_limit: int):
    """RLIMIT_AS: the current address space + :data:`MEMORY_HEADROOM`; RLIMIT_FSIZE: ``file_limit``."""
    size = _vm_size()
    old_as = resource.getrlimit(resource.RLIMIT_AS)
    old_fsize = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_AS, (size + MEMORY_HEADROOM, old_as[1]))
    resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, old_fsize[1]))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, old_as)
        resource.setrlimit(resource.RLIMIT_FSIZE, old_fsize)


def _vm_size() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError("no VmSize in /proc/self/status")


class _Drain(threading.Thread):
    """Reads a pipe to its end, keeping the head and the tail and counting the bytes."""

    def __init__(self, fd: int) -> None:
        super().__init__(daemon=True)
        self.fd, self.head, self.tail, self.total = fd, b"", b"", 0

    def run(self) -> None:
        while chunk := os.read(self.fd, 65536):
            self.total += len(chunk)
            if len(self.head) < KEEP:
                self.head += chunk[:KEEP - len(self.head)]
            self.tail = (self.tail + chunk)[-KEEP:]
        os.close(self.fd)


class _Capture:
    """File descriptors 1 and 2 into pipes for the duration of a ``with`` block."""

    def __enter__(self) -> _Capture:
        sys.stdout.flush()
        sys.stderr.flush()
        self.saved, self.drains = [], []
        for fd in (1, 2):
            r, w = os.pipe()
            self.saved.append(os.dup(fd))
            os.dup2(w, fd)
            os.close(w)
            drain = _Drain(r)
            drain.start()
            self.drains.append(drain)
        return self

    def __exit__(self, *exc: object) -> None:
        with contextlib.suppress(OSError, ValueError):
            sys.stdout.flush()
        with contextlib.suppress(OSError, ValueError):
            sys.stderr.flush()
        for fd, saved in zip((1, 2), self.saved):
            os.dup2(saved, fd)
            os.close(saved)
        for drain in self.drains:
            drain.join()

    @property
    def total(self) -> int:
        return sum(d.total for d in self.drains)

    def error_line(self) -> str:
        """The last error line on stderr (``dronerace: error: ...`` or argparse's ``...: error: ...``),
        whole when stderr was short."""
        text = self.drains[1].tail.decode("utf-8", "replace")
        lines = [ln for ln in text.splitlines() if ": error: " in ln]
        return lines[-1] if lines else text.strip().splitlines()[-1] if text.strip() else ""
