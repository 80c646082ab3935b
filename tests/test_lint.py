"""The lint: ``ruff check`` with the configuration in pyproject.toml ([tool.ruff]) passes on the repository."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(importlib.util.find_spec("ruff") is None,
                    reason='ruff is not installed (pip install -e ".[test]" brings it)')
def test_ruff_check_passes() -> None:
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise", "."],
                         cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, f"ruff check found problems (fix them; safe fixes: ruff check --fix):\n" \
                                f"{out.stdout}{out.stderr}"
