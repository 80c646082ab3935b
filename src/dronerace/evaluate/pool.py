"""Fly a suite's cases one after another, or in parallel worker processes (``eval --jobs``).

Cases are independent: each builds its own env from its own seed (:attr:`Case.seed`) and the
policy acts deterministically, so a case flown in a worker gives the same
:class:`~dronerace.evaluate.rollout.CaseRollout` as in the main process, bit for bit (tested);
workers change only the wall time. Each worker is a fresh (spawned) interpreter with the main
process's torch thread count; it ignores Ctrl-C, which the main process handles by terminating
the workers, and a worker that dies (killed, out of memory) is a clear error, not a hang. A case
flown by two suites (``--suite all``) is flown once.
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
import queue
import signal
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import replace

import torch

from dronerace.env.config import EnvCfg
from dronerace.env.memory import check_memory
from dronerace.errors import DroneraceError
from dronerace.evaluate.rollout import CaseRollout, case_memory, fly_case
from dronerace.evaluate.suites import Case

MAX_JOBS = 64
"""``--jobs`` at most (one worker process per job)."""
_POLL_S = 0.2
"""s between the main process's looks at the workers' progress."""
_progress: mp.Queue | None = None  # a worker's queue of newly completed episode counts


def fly_cases(cases: list[Case], policy_spec: str, base: EnvCfg, device: str, jobs: int = 1,
              on_progress: Callable[[int], None] = lambda n: None, record: int = 0,
              on_case: Callable[[Case], None] = lambda c: None) -> list[CaseRollout]:
    """:func:`~dronerace.evaluate.rollout.fly_case` for every case, in the order of ``cases``.

    Args:
        jobs: worker processes; 1 flies every case in this process.
        on_progress: called with the number of newly completed episodes (a case flown twice counts
            its episodes twice, when its second place is reached).
        on_case: called as each case starts, with ``jobs`` = 1 only.

    Raises:
        DroneraceError: ``jobs`` out of range, the ``jobs`` largest cases together over the
            memory limit (before any is flown), or a case's own error.
    """
    if not 1 <= jobs <= MAX_JOBS:
        raise DroneraceError(f"--jobs must lie in [1, {MAX_JOBS}] worker processes, got {jobs}")
    keys = {c: replace(c, name="", suite="") for c in cases}  # a track in two suites is flown once
    unique = list(dict.fromkeys(keys.values()))
    jobs = min(jobs, len(unique))
    if jobs == 1:
        flown: dict[Case, CaseRollout] = {}
        for case in cases:
            on_case(case)
            if keys[case] not in flown:
                flown[keys[case]] = fly_case(case, policy_spec, base, device, on_progress, record)
            else:
                on_progress(case.episodes)
    else:
        _check_parallel_memory(unique, base, device, record, jobs)
        flown = _fly_parallel(unique, policy_spec, base, device, jobs, on_progress, record)
        on_progress(sum(c.episodes for c in cases) - sum(c.episodes for c in unique))
    return [replace(flown[keys[c]], case=c) for c in cases]


def _check_parallel_memory(cases: list[Case], base: EnvCfg, device: str, record: int, jobs: int) -> None:
    """Refuse ``jobs`` workers whose largest cases, flown at once, exceed the memory limit."""
    largest = sorted((case_memory(c, base, record) for c in cases), reverse=True)[:jobs]
    check_memory(sum(largest), f"{jobs} cases flown at once (--jobs {jobs})", device,
                 "give fewer --jobs (or --episodes)")


def _fly_parallel(cases: list[Case], policy_spec: str, base: EnvCfg, device: str, jobs: int,
                  on_progress: Callable[[int], None], record: int) -> dict[Case, CaseRollout]:
    ctx = mp.get_context("spawn")  # a fork would inherit torch's and Warp's threads and state
    progress = ctx.Queue()
    # the longest cases first (random levels: ten episodes per env), so no worker starts one last
    order = sorted(cases, key=lambda c: c.episodes_per_env * c.timeout_s, reverse=True)
    others = set(mp.active_children())  # a caller's own child processes, which must be left alone
    pool = ProcessPoolExecutor(jobs, mp_context=ctx, initializer=_init_worker,
                               initargs=(progress, torch.get_num_threads()))
    try:
        pending = {pool.submit(_fly_in_worker, c, policy_spec, base, device, record): c for c in order}
        flown: dict[Case, CaseRollout] = {}
        while pending:
            done, _ = wait(pending, timeout=_POLL_S, return_when=FIRST_COMPLETED)
            _drain(progress, on_progress)
            for future in done:
                case = pending.pop(future)
                try:
                    flown[case] = pickle.loads(future.result())  # a worker's own error is raised here
                except BrokenProcessPool:
                    raise DroneraceError(f"a worker process died while flying case {case.name} (killed, or out "
                                         "of memory?); give fewer --jobs") from None
        _drain(progress, on_progress)
        return flown
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
        for child in set(mp.active_children()) - others:  # on an error or Ctrl-C, the other cases stop at once
            child.terminate()
            child.join()


def _drain(progress: mp.Queue, on_progress: Callable[[int], None]) -> None:
    """Pass on every episode count the workers have reported so far."""
    while True:
        try:
            on_progress(progress.get_nowait())
        except queue.Empty:
            return


def _init_worker(progress: mp.Queue, threads: int) -> None:
    global _progress
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process handles Ctrl-C
    torch.set_num_threads(threads)
    _progress = progress


def _fly_in_worker(case: Case, policy_spec: str, base: EnvCfg, device: str, record: int) -> bytes:
    """One case in a worker; the rollout pickled by value (not as shared-memory tensors)."""
    assert _progress is not None
    rollout = fly_case(case, policy_spec, base, device, _progress.put, record)
    return pickle.dumps(rollout, protocol=pickle.HIGHEST_PROTOCOL)
