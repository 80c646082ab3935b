"""Hostile input in miniature (benchmarks/robustness.py runs >= 10,000 cases): mutated track files,
malformed config overrides and odd CLI arguments are accepted or refused with a clear error, never
a traceback."""

from __future__ import annotations

import random

import pytest
from fuzz_cases import run_case


@pytest.mark.parametrize("kind", ["track", "override", "cli"])
def test_hostile_inputs_never_raise_a_traceback(kind, tmp_path, capsys):
    rng = random.Random(f"robustness-{kind}")
    failures = [f for f in (run_case(kind, rng, tmp_path) for _ in range(120)) if f is not None]
    capsys.readouterr()
    assert not failures, failures[0]
