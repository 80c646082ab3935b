"""Cases flown by worker processes (`eval --jobs`) are those one process flies, bit for bit; the
evaluation's Warp physics flies as the torch step does."""

from dataclasses import replace

import pytest
import torch

from dronerace.app.evaluate import _base_cfg
from dronerace.cli import main
from dronerace.env import memory
from dronerace.errors import DroneraceError
from dronerace.evaluate import pool
from dronerace.evaluate.pool import fly_cases
from dronerace.evaluate.rollout import CaseRollout
from dronerace.evaluate.suites import QUICK, build_cases
from dronerace.sim.config import Backend


def _cases() -> list:
    (level,) = build_cases("all", QUICK, seed=3, level=1, tracks_per_level=2, episodes=2)
    (kebab,) = build_cases("all", QUICK, seed=4, track="kebab", episodes=2)
    level, kebab = replace(level, timeout_s=2.0), replace(kebab, timeout_s=3.0)
    return [level, kebab, replace(kebab, name="kebab-again", suite="hard")]  # the last one is flown once


def _same(a: CaseRollout, b: CaseRollout) -> bool:
    tables = all(torch.equal(getattr(a.table, f), getattr(b.table, f)) for f in vars(a.table))
    samples = all(torch.equal(getattr(a.samples, f), getattr(b.samples, f)) for f in vars(a.samples))
    paths = [(t.env, t.index, t.termination) for t in a.trajectories] == \
        [(t.env, t.index, t.termination) for t in b.trajectories]
    return tables and samples and paths and all(
        torch.equal(s.pos_w, t.pos_w) and torch.equal(s.speed, t.speed) for s, t in zip(a.trajectories, b.trajectories))


def test_two_jobs_fly_every_case_as_one_process_does() -> None:
    cases = _cases()
    base = _base_cfg("scripted", None, None)
    counts: dict[int, list[int]] = {1: [], 2: []}
    one, two = (fly_cases(cases, "scripted", base, "cpu", jobs, counts[jobs].append) for jobs in (1, 2))
    assert [r.case for r in one] == [r.case for r in two] == cases
    assert all(_same(a, b) for a, b in zip(one, two))
    assert sum(counts[1]) == sum(counts[2]) == sum(c.episodes for c in cases)
    assert int(one[0].table.steps.sum()) > 0


@pytest.mark.parametrize("jobs", [0, pool.MAX_JOBS + 1])
def test_jobs_out_of_range_are_refused(jobs: int) -> None:
    with pytest.raises(DroneraceError, match=r"--jobs must lie in \[1, 64\] worker processes"):
        fly_cases(_cases(), "scripted", _base_cfg("scripted", None, None), "cpu", jobs)


def test_the_cli_refuses_jobs_below_one(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--quick", "--jobs", "0"])
    assert exc.value.code == 2
    assert "argument --jobs: 0 is out of range [1, 1024]" in capsys.readouterr().err


def test_parallel_cases_that_do_not_fit_together_are_refused_before_any_flies(monkeypatch) -> None:
    monkeypatch.setattr(memory, "machine_memory", lambda: 4 * 2**30)  # the limit is 3 GiB
    monkeypatch.setattr(pool, "case_memory", lambda case, base, record: 2 * 2**30)  # each fits alone
    monkeypatch.setattr(pool, "_fly_parallel", lambda *a: pytest.fail("a case was flown"))
    with pytest.raises(DroneraceError, match=r"2 cases flown at once \(--jobs 2\) needs about 4\.0 GiB of "
                                             r"memory, more than the limit of 3\.0 GiB.*give fewer --jobs"):
        fly_cases(_cases(), "scripted", _base_cfg("scripted", None, None), "cpu", 2)


def test_the_pool_stops_only_its_own_workers(monkeypatch) -> None:
    """A caller's own child process survives an evaluation with --jobs (the pool once terminated
    every child of the main process)."""
    import multiprocessing as mp
    import time

    mine = mp.get_context("spawn").Process(target=time.sleep, args=(60,))
    mine.start()
    try:
        fly_cases(_cases()[:2], "scripted", _base_cfg("scripted", None, None), "cpu", 2)
        assert mine.is_alive()
    finally:
        mine.terminate()
        mine.join()


def test_a_worker_that_dies_is_a_clear_error_not_a_hang(tmp_path, monkeypatch) -> None:
    (tmp_path / "dies_in_worker.py").write_text(
        "import os\n\ndef act(obs):\n    os._exit(9)  # as the kernel's out-of-memory killer ends a process\n")
    monkeypatch.syspath_prepend(str(tmp_path))  # spawned workers get this process's sys.path
    cases = _cases()[:2]
    with pytest.raises(DroneraceError, match=r"a worker process died while flying case .* give fewer --jobs"):
        fly_cases(cases, "dies_in_worker:act", _base_cfg("scripted", None, None), "cpu", 2)


def test_evaluation_flies_warp_physics_unless_told_and_gets_the_torch_steps_results() -> None:
    assert _base_cfg("scripted", None, None).sim.backend is Backend.WARP
    shipped = _base_cfg("shipped", None, None).sim
    assert shipped.backend is Backend.WARP and not shipped.compile  # the training preset compiles
    torch_cfg = _base_cfg("shipped", None, ["sim.backend=torch"])
    assert torch_cfg.sim.backend is Backend.TORCH
    (case,) = build_cases("all", QUICK, seed=2, track="kebab", episodes=3)
    case = replace(case, timeout_s=3.0)
    warp, eager = (fly_cases([case], "shipped", cfg, "cpu")[0]
                   for cfg in (_base_cfg("shipped", None, None), torch_cfg))
    assert _same(warp, eager)
