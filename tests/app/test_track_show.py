"""Plots: show_track writes a PNG for a track and a level; bad requests are user errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from dronerace.errors import DroneraceError
from dronerace.app.track import show_track

PNG_MAGIC = b"\x89PNG"


def test_show_track_file_and_level(tmp_path):
    out = show_track("kebab_obstacles", None, 0, tmp_path / "k.png")
    assert out == tmp_path / "k.png" and out.read_bytes()[:4] == PNG_MAGIC
    out = show_track(None, 3, 1, tmp_path / "l3.png")
    assert out.stat().st_size > 10_000


def test_default_name_in_cwd(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert show_track(None, 1, 7, None) == tmp_path / "level1_seed7.png"
    assert (tmp_path / "level1_seed7.png").read_bytes()[:4] == PNG_MAGIC


@pytest.mark.parametrize("file, level, message", [
    ("nope", None, "unknown track 'nope'; shipped tracks: .*kebab"),
    (None, 9, "unknown difficulty level 9; choose one of 1, 2, 3, 4"),
    ("kebab", 1, "not both"),
    (None, None, "not both"),
])
def test_bad_requests(tmp_path, file, level, message):
    with pytest.raises(DroneraceError, match=message):
        show_track(file, level, 0, tmp_path / "x.png")


def test_missing_output_folder(tmp_path):
    with pytest.raises(DroneraceError, match="does not exist"):
        show_track("kebab", None, 0, tmp_path / "no" / "x.png")


def test_cli_track_show(tmp_path):
    from dronerace.cli import main

    assert main(["track", "show", "circle", "--out", str(tmp_path / "c.png")]) == 0
    assert (tmp_path / "c.png").exists()
    assert main(["track", "show", "nope"]) == 2


def test_out_folder_gets_the_default_name_and_unwritable_is_an_error(tmp_path):
    """`track show --out DIR` printed DIR while it wrote DIR.png (issue)."""
    assert show_track("kebab", None, 0, tmp_path) == tmp_path / "kebab.png"
    assert (tmp_path / "kebab.png").stat().st_size > 1000
    target = Path("/proc/dronerace-plot.png")  # a folder nobody, root included, may create files in
    if not target.parent.is_dir():
        pytest.skip("needs Linux /proc")
    with pytest.raises(DroneraceError, match="/proc/dronerace-plot.png: cannot write the plot"):
        show_track("kebab", None, 0, target)
