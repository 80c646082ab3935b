"""Plots: show_track writes a PNG for a track and a level; bad requests are user errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from dronerace.app.track import show_track
from dronerace.errors import DroneraceError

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
    out = tmp_path / "no" / "x.png"
    with pytest.raises(DroneraceError, match=f"^--out {out}: the folder {out.parent} does not exist$"):
        show_track("kebab", None, 0, out)


def test_a_long_missing_output_folder_is_cut_in_the_message(tmp_path, long_path):
    with pytest.raises(DroneraceError, match=r"^--out .*\.\.\.: the folder .*\.\.\. does not exist$") as exc:
        show_track("kebab", None, 0, tmp_path / long_path / "x.png")
    assert len(str(exc.value)) < 450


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


TRACK = """name: {name}
waypoints:
  - {{position: [0, 0, 1.5], size: 1.8, gate: false}}
  - {{position: [8, 1, 1.6], size: 1.5}}
"""


@pytest.mark.parametrize("name, stem", [
    ("{tmp}/abs_escape", "{tmpslug}_abs_escape"),  # an absolute path wrote the PNG there
    ("../x", "_._x"),                                 # ../ left --out DIR
    ("a/b", "a_b"),
    ("..", "_."),
    ("'  ..\\\\evil .png'", "__..__evil_.png"),
])
def test_a_track_name_never_leaves_the_output_folder(tmp_path, monkeypatch, name, stem):
    """The track's `name` decided where `track show` wrote (issue): it is made a safe file name."""
    outside = tmp_path / "outside"
    out_dir, cwd = outside / "out", outside / "cwd"
    out_dir.mkdir(parents=True)
    cwd.mkdir()
    tmpslug = "".join(c if c.isalnum() or c in "-_." else "_" for c in str(tmp_path))
    track = tmp_path / "t.yaml"
    track.write_text(TRACK.format(name=name.format(tmp=tmp_path)))
    written = show_track(str(track), None, 0, out_dir)
    assert written.parent == out_dir and written.name == stem.format(tmpslug=tmpslug) + ".png"
    monkeypatch.chdir(cwd)
    assert show_track(str(track), None, 0, None).parent == cwd
    files = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*") if p.is_file())
    assert files == sorted([Path("t.yaml"), written.relative_to(tmp_path), Path("outside/cwd") / written.name])


def test_a_long_file_name_gives_a_short_png_name(tmp_path):
    track = tmp_path / ("n" * 240 + ".yaml")  # no `name`: the 240-character stem is the name
    track.write_text(TRACK.format(name="x").split("\n", 1)[1])
    written = show_track(str(track), None, 0, tmp_path)
    assert written.parent == tmp_path and len(written.name) == 84 and written.read_bytes()[:4] == PNG_MAGIC


def test_cli_bad_track_name_is_one_line_exit_2(tmp_path, capsys):
    from dronerace.cli import main

    track = tmp_path / "t.yaml"
    track.write_text(TRACK.format(name='"a\\0b"'))
    assert main(["track", "show", str(track), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{track}: name: 'a\\x00b' holds the control character" in err
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("name", ["nope.pt", "shipped.PT", "k.png.bak", "no_suffix"])
def test_out_must_be_a_png_path(tmp_path, monkeypatch, capsys, name):
    """Found by the fuzzer: `track show T --out nope.pt` wrote a PNG named nope.pt (so `--out
    policies/shipped.pt` overwrote a checkpoint with the image). Refused before anything is drawn."""
    from dronerace.app import track as track_module
    from dronerace.cli import main

    def no_drawing(*args, **kwargs):
        raise AssertionError("the track was drawn")

    monkeypatch.setattr(track_module, "track_views", no_drawing)
    existing = tmp_path / name
    existing.write_bytes(b"a checkpoint")
    assert main(["track", "show", "kebab", "--out", str(existing)]) == 2
    err = capsys.readouterr().err
    assert err == f"dronerace: error: --out {existing}: the file name must end in .png (track show writes a PNG image)\n"
    assert existing.read_bytes() == b"a checkpoint"
    assert main(["track", "show", "kebab", "--out", str(tmp_path / "new.pt")]) == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


def test_out_suffix_is_case_insensitive_and_a_long_bad_one_is_cut(tmp_path, long_path, capsys):
    from dronerace.cli import main

    assert show_track("kebab", None, 0, tmp_path / "K.PNG").read_bytes()[:4] == PNG_MAGIC
    assert main(["track", "show", "kebab", "--out", str(tmp_path / long_path / "x.pt")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: --out ") and "...: the file name must end in .png" in err
    assert err.count("\n") == 1 and len(err) < 450, len(err)
