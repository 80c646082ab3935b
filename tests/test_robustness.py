"""The fuzzer in miniature (benchmarks/robustness.py runs >= 10,000 cases per format): a few
derandomized hypothesis cases of every format through the real entry points, judged by the same
oracle, must show no defect; and the oracle flags planted defects of each kind it looks for."""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import pytest
from fuzz import entries, formats, harness
from fuzz.campaign import campaign
from fuzz.harness import Case, Outcome, Runner

SLICE = {"track": 25, "env_config": 25, "train_config": 25, "override": 25, "replay": 15, "checkpoint": 12,
         "run_dir": 6, "cli": 8, "gym": 25, "disk": 3, "interrupt": 2}
"""Cases per format in the test suite (the whole file runs in about 30 s on 2 shared cores)."""


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory) -> tuple[Runner, formats.Templates]:
    root = tmp_path_factory.mktemp("fuzz")
    (root / "canary").mkdir()
    (root / "canary" / "victim.png").write_bytes(b"not to be overwritten")
    runner = Runner(root)
    state, answer = runner.call("templates", None, 300)
    assert state == "ok", answer
    yield runner, formats.Templates(root=str(root), **answer)
    runner.close()


@pytest.mark.parametrize("fmt", list(SLICE))
def test_no_defect_in_a_slice_of_every_format(sandbox, fmt: str) -> None:
    runner, templates = sandbox
    tally = campaign(fmt, formats.FORMATS[fmt](templates), runner, SLICE[fmt], 0, derandomize=True)
    assert tally.cases == SLICE[fmt]
    assert not tally.defective, "\n\n".join(tally.first.values())


# ------------------------------------------------------------------ the oracle flags what it must


def _planted(case: Case, where: Path) -> Outcome:
    """An entry point with the defect ``case.args["plant"]``."""
    plant = case.args["plant"]
    if plant == "traceback":
        raise ValueError("a raw error")
    if plant == "slow":
        end = time.process_time() + case.limit_s + 0.05
        while time.process_time() < end:  # the bound is in CPU seconds
            pass
    if plant == "long message":
        return Outcome("refused", "x" * 3000)
    if plant == "write outside":
        (where / "escaped.png").write_bytes(b"\x89PNG")
    if plant == "write where named":  # ``--run-dir ../../named`` from out/: outside the case, where the user said
        (where.parent / "named").mkdir()
        (where.parent / "named" / "config.yaml").write_text("x: 1\n")
    if plant == "input modified":
        (where / "in" / "track.yaml").write_text("changed: true\n")
    if plant == "partial output":
        (where / "out" / "report.html").write_text("<html><body>cut sho")
    if plant == "code executed":
        (where.parent / harness.MARKER).mkdir()
    if plant == "output flood":
        os.write(1, b"x" * (harness.MAX_OUTPUT + 1))
    return Outcome("refused" if plant in ("false refusal", "bad refusal") else "accepted", "refused")


@pytest.mark.parametrize("plant, case_kw", [
    ("traceback", {}), ("slow", {"limit_s": 0.05}), ("long message", {}), ("write outside", {}),
    ("input modified", {}), ("partial output", {}), ("code executed", {}), ("output flood", {}),
    ("false refusal", {"must_accept": True}), ("bad refusal", {"refusal_says": ("unsafe",)}),
    ("silent accept", {"must_refuse": ("a rule",)}),
    ("silent accept", {"yaml_inputs": ("in/track.yaml",)}),
])
def test_the_oracle_flags_each_kind_of_defect(tmp_path: Path, monkeypatch, plant: str, case_kw: dict) -> None:
    """Each kind of defect, planted in a fake entry point, is judged a defect of that kind (the YAML
    rules: a duplicate key in an accepted file)."""
    monkeypatch.setitem(entries.ENTRIES, "planted", _planted)
    files = {"in/track.yaml": b"name: a\nname: b\nwaypoints: []\n"}
    case = Case("test", "planted", files, {"plant": plant}, **case_kw)
    verdict = harness.execute(case, tmp_path)
    assert plant in verdict.defects, verdict
    clean = harness.execute(Case("test", "planted", {"in/track.yaml": b"name: a\n"}, {"plant": "none"}), tmp_path)
    assert clean.defects == [], clean


def test_a_write_where_the_command_line_names_is_no_defect_even_outside_the_case(tmp_path: Path, monkeypatch) -> None:
    """``train --run-dir ../../escaped`` writes there, as asked: the fuzzer called it a write outside
    (the cli format at seed 2), because the places a case may write dropped every named path that
    climbs out of the case's folder. A write anywhere else still is one."""
    monkeypatch.setitem(entries.ENTRIES, "planted", _planted)
    writes = formats._named(["train", "--run-dir", "../../named"])
    assert "../named" in writes
    named = harness.execute(Case("test", "planted", {}, {"plant": "write where named"}, writes=writes), tmp_path)
    assert named.defects == [], named
    shutil.rmtree(tmp_path / "named")
    unnamed = harness.execute(Case("test", "planted", {}, {"plant": "write where named"}), tmp_path)
    assert "write outside" in unnamed.defects, unnamed


@pytest.mark.parametrize("started, rewrites, broken", [
    (False, "config.yaml", "a refused resume leaves the run's files as they were (changed: config.yaml)"),
    (True, "config.yaml", None),  # it trained, then failed: its config and logs may change
    (True, "checkpoints/model_000001.pt", "a failed resume never rewrites a checkpoint it had"),
])
def test_the_oracle_judges_a_failed_resume_by_whether_it_started(tmp_path: Path, monkeypatch, started: bool,
                                                                 rewrites: str, broken: str | None) -> None:
    """A resume that exits 2 before training must leave every file; one that trained and then
    diverged may log, never rewrite a checkpoint it had (the fuzzer's first rule flagged both)."""
    import json

    import torch

    import dronerace.cli

    run = tmp_path / "in" / "run"
    (run / "checkpoints").mkdir(parents=True)
    torch.save({"w": torch.zeros(2)}, run / "checkpoints" / "model_000001.pt")
    (run / "config.yaml").write_text("num_envs: 4\n")
    (run / "meta.json").write_text(json.dumps({"starts": [{"iteration": 0}]}))

    def fake_main(argv):
        if started:
            (run / "meta.json").write_text(json.dumps({"starts": [{"iteration": 0}, {"iteration": 1}]}))
        target = run / rewrites
        if target.suffix == ".pt":
            torch.save({"w": torch.ones(2)}, target)
        else:
            target.write_text("num_envs: 8\n")
        return 2

    monkeypatch.setattr(dronerace.cli, "main", fake_main)
    outcome = entries.cli(Case("run_dir", "cli", {}, {"argv": ["train", "--resume", "../in/run"], "run": "in/run"}),
                          tmp_path)
    assert outcome.status == "refused"
    assert entries._starts(run) == 1 + started
    (tmp_path / "deep").mkdir()
    (tmp_path / "deep" / "meta.json").write_text("[" * 100_000 + "]" * 100_000)  # as the fuzzer damages it
    assert entries._starts(tmp_path / "deep") == 0
    found = [b for b in outcome.broken if "resume" in b]
    assert len(found) == (broken is not None) and all(broken in b for b in found)


def test_a_command_that_leaves_grad_off_is_one_defect_and_the_next_case_starts_clean() -> None:
    """The interrupt fuzzer trains in one process: a case that left torch's grad mode off made every
    later case fail (1,302 'defects' of 2,000 at 200f410, one cause). The rule flags the case and
    restores the mode."""
    import torch

    assert entries._grad_mode_rule() == []
    torch.set_grad_enabled(False)
    try:
        assert entries._grad_mode_rule() == ["the command left torch's grad mode off"]
        assert torch.is_grad_enabled()
    finally:
        torch.set_grad_enabled(True)


def test_a_ctrl_c_that_lands_as_main_gives_sigint_back_is_the_callers(monkeypatch) -> None:
    """The interrupt fuzzer at a5edbc2 counted a KeyboardInterrupt raised inside main's restore of the
    caller's SIGINT handler (three SIGINTs within 1.1 ms, 1 of 5,000 cases): the caller's own handler
    raised it, so it is the caller's. The oracle tells it from one that escaped a command."""
    import signal

    from dronerace import cli

    real, armed = signal.signal, [True]

    def set_then_ctrl_c(sig, handler):
        old = real(sig, handler)
        if handler is signal.default_int_handler and armed:
            armed.pop()
            signal.raise_signal(signal.SIGINT)  # handled before this returns, by the handler just set
        return old

    previous = real(signal.SIGINT, signal.default_int_handler)
    try:
        monkeypatch.setattr(signal, "signal", set_then_ctrl_c)
        with pytest.raises(KeyboardInterrupt) as caller_s:
            cli.main([])
        monkeypatch.undo()
        assert entries.given_back(caller_s.value)
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        real(signal.SIGINT, previous)

    def escaped() -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt) as escaped_one:
        escaped()
    assert not entries.given_back(escaped_one.value)
