"""The results tables of README.md and policies/README.md are what scripts/results_tables.py writes
from the committed result files (one source for every number; it only reads JSON and YAML)."""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("results_tables", ROOT / "scripts" / "results_tables.py")
results_tables = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(results_tables)


@pytest.mark.parametrize("path", sorted(results_tables.TABLES))
def test_committed_tables_are_generated(path: str) -> None:
    text = (ROOT / path).read_text()
    assert results_tables.render(path, text) == text, f"{path}: run .venv/bin/python scripts/results_tables.py"


def test_every_source_file_is_committed_in_the_repo() -> None:
    for name, rel in results_tables.SOURCES.items():
        assert (ROOT / rel).is_file(), name
    for _, _, _, log, config, _ in results_tables.STAGES:
        if log is not None:
            assert (ROOT / log).is_file() and (ROOT / config).is_file()


def test_a_changed_number_is_caught(tmp_path, monkeypatch) -> None:
    """A table edited by hand (or a result file changed without regenerating) fails the check."""
    text = (ROOT / "README.md").read_text()
    edited = text.replace("| level 1 success |", "| level 1 success (edited) |", 1)
    assert edited != text and results_tables.render("README.md", edited) != edited
