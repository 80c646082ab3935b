"""One fuzz campaign: hypothesis draws cases of one format, a worker runs and judges each.

The benchmark (benchmarks/robustness.py) and the fast slice (tests/test_robustness.py) both call
:func:`campaign`. Hypothesis only generates here (no shrinking, no example database): a defect is
counted and its first case kept, and the campaign goes on.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

from hypothesis import HealthCheck, Phase, given, seed, settings
from hypothesis import strategies as st

from fuzz.harness import Case, Runner, Verdict


class _OutOfTime(BaseException):
    """Ends a campaign at its time budget (a BaseException: hypothesis lets it through)."""


@dataclass
class Tally:
    """What a campaign ran: cases by status, defects by kind, the first case of each kind."""

    format: str
    cases: int = 0
    status: Counter = field(default_factory=Counter)
    defects: Counter = field(default_factory=Counter)
    defective: int = 0
    first: dict[str, str] = field(default_factory=dict)
    entries: Counter = field(default_factory=Counter)
    wall_s: float = 0.0
    case_s: float = 0.0
    stopped: str = "all cases ran"

    def add(self, case: Case, verdict: Verdict) -> None:
        self.cases += 1
        self.status[verdict.status] += 1
        self.entries[case.entry if case.entry != "cli" else "cli " + " ".join(case.args["argv"][:2])[:24]] += 1
        self.case_s += verdict.wall_s
        if verdict.defects:
            self.defective += 1
        for kind in verdict.defects:
            self.defects[kind] += 1
            self.first.setdefault(kind, verdict.detail[:3000])


def campaign(fmt: str, strategy: st.SearchStrategy[Case], runner: Runner, cases: int, at_seed: int,
             budget_s: float | None = None, on_case: Callable[[Tally, Case, Verdict], None] | None = None,
             derandomize: bool = False) -> Tally:
    """Run up to ``cases`` cases of ``strategy`` (stopping at ``budget_s`` s of wall time); ``on_case``
    sees each judged case."""
    tally = Tally(fmt)
    t0 = time.perf_counter()

    @settings(max_examples=cases, database=None, deadline=None, derandomize=derandomize, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck), print_blob=False)
    @seed(at_seed)
    @given(strategy)
    def body(case: Case) -> None:
        if budget_s is not None and time.perf_counter() - t0 > budget_s:
            raise _OutOfTime
        verdict = runner.run(case)
        tally.add(case, verdict)
        if on_case is not None:
            on_case(tally, case, verdict)

    try:
        body()
    except _OutOfTime:
        tally.stopped = f"stopped at the time budget of {budget_s:.0f} s"
    tally.wall_s = time.perf_counter() - t0
    return tally
