"""atomic: the one check behind every output option's "the folder does not exist"; atomic writes of
names up to the file system's limit."""

import os
from pathlib import Path

import pytest

from dronerace.atomic import NAME_MAX, atomic_path, check_output_folder, check_suffix, name_max, temp_glob, write_atomic
from dronerace.cfg import MAX_SHOWN
from dronerace.errors import DroneraceError


def test_check_output_folder(tmp_path: Path, long_path: str) -> None:
    check_output_folder(tmp_path / "x.onnx", "--onnx")  # an existing folder
    check_output_folder(Path("x.onnx"), "--onnx")  # a bare name: the working directory
    (tmp_path / "afile").write_text("x")
    for folder in (tmp_path / "missing", tmp_path / "afile"):  # no folder, and a file where the folder should be
        with pytest.raises(DroneraceError) as exc:
            check_output_folder(folder / "x.onnx", "--onnx")
        assert str(exc.value) == f"--onnx {folder}/x.onnx: the folder {folder} does not exist"
    with pytest.raises(DroneraceError) as exc:  # a 3000-character path: both paths cut
        check_output_folder(tmp_path / long_path / "x.png", "--plot")
    shown = str(tmp_path / long_path)[:MAX_SHOWN - 3] + "..."
    assert str(exc.value) == f"--plot {shown}: the folder {shown} does not exist"


def test_check_suffix(tmp_path: Path, long_path: str) -> None:
    """The one suffix rule of the outputs whose format the command fixes (track show --out, fly --plot,
    replay --video and --out, export --onnx): case-insensitive, one line, the path cut."""
    for name in ("x.png", "X.PNG", "dir.d/x.Png"):
        check_suffix(tmp_path / name, (".png",), "--out", "a PNG image")
    check_suffix("ep.GIF", (".mp4", ".gif"), "--video", "a video")
    for name in ("x.pt", "x.png.bak", "x", ".png", "x.pngg"):
        with pytest.raises(DroneraceError) as exc:
            check_suffix(tmp_path / name, (".png",), "--out", "track show writes a PNG image")
        assert str(exc.value) == f"--out {tmp_path / name}: the file name must end in .png (track show writes a PNG image)"
    with pytest.raises(DroneraceError, match=r"^--video .*\.\.\.: the file name must end in \.mp4 or \.gif \(v\)$") as exc:
        check_suffix(tmp_path / long_path / "ep.avi", (".mp4", ".gif"), "--video", "v")
    assert len(str(exc.value)) < MAX_SHOWN + 60


LONG_NAMES = ["a" * 245 + ".onnx", "ü" * 123 + ".pdf", "😀" * 61 + "ab.png"]
"""250-byte names, legal as final names: ASCII, 2-byte and 4-byte UTF-8 characters (a cut falls within one)."""


@pytest.mark.parametrize("name", LONG_NAMES)
def test_long_name_writes_atomically(tmp_path: Path, name: str) -> None:
    assert len(os.fsencode(name)) == 250
    path = tmp_path / name
    with atomic_path(path) as tmp:
        assert len(os.fsencode(tmp.name)) <= NAME_MAX
        assert tmp.name.endswith(f".tmp{path.suffix}")  # the suffix kept, for writers that infer a format
        assert tmp.name.startswith(f".{name[:50]}")
        tmp.write_bytes(b"first")
    assert write_atomic(path, "second") == path
    assert path.read_text() == "second"
    assert os.listdir(tmp_path) == [name]  # no temporary file left


@pytest.mark.parametrize("name", LONG_NAMES)
def test_long_name_failed_write_leaves_old_file(tmp_path: Path, name: str) -> None:
    path = tmp_path / name
    path.write_text("old")
    with pytest.raises(RuntimeError, match="midway"), atomic_path(path) as tmp:
        tmp.write_bytes(b"half")
        raise RuntimeError("midway")
    assert path.read_text() == "old"
    assert os.listdir(tmp_path) == [name]


def test_a_name_longer_than_the_limit_fails_before_the_write(tmp_path: Path) -> None:
    """The temporary name is cut to fit, the final one cannot be: refused on entry, not after the write."""
    entered = []
    with pytest.raises(DroneraceError, match="File name too long"):
        with atomic_path(tmp_path / ("v" * (NAME_MAX - 3) + ".gif")):
            entered.append(True)
    assert entered == [] and list(tmp_path.iterdir()) == []


def test_temporary_names_fit_the_folders_own_limit(tmp_path: Path, monkeypatch) -> None:
    """Issue 36: the limit was a fixed 255 bytes; a file system with shorter names (eCryptfs: 143)
    refused the temporary file of a name it takes."""
    asked = []

    def pathconf(folder, name: str) -> int:
        asked.append((Path(folder), name))
        return 40

    monkeypatch.setattr(os, "pathconf", pathconf)
    assert name_max(tmp_path) == 40
    name = "a" * 35 + ".onnx"  # 40 bytes: as long as the folder takes
    with atomic_path(tmp_path / name) as tmp:
        assert len(os.fsencode(tmp.name)) == 40 and tmp.name.endswith(".tmp.onnx")
        tmp.write_bytes(b"graph")
    assert (tmp_path / name).read_bytes() == b"graph" and os.listdir(tmp_path) == [name]
    assert asked[-1] == (tmp_path, "PC_NAME_MAX")
    assert temp_glob(name, tmp_path) == f".{'a' * 16}.onnx.*.tmp*"
    with pytest.raises(DroneraceError, match="File name too long"), atomic_path(tmp_path / ("b" + name)):
        pass


@pytest.mark.parametrize("fault", [OSError(95, "Operation not supported"), ValueError("unrecognized"), None])
def test_name_max_is_255_where_the_file_system_cannot_say(tmp_path: Path, monkeypatch, fault: Exception | None) -> None:
    """pathconf raising (a file system or platform without the name), or missing (Windows): 255 bytes."""
    if fault is None:
        monkeypatch.delattr(os, "pathconf")
    else:
        def pathconf(folder, name: str) -> int:
            raise fault

        monkeypatch.setattr(os, "pathconf", pathconf)
    assert name_max(tmp_path) == NAME_MAX == 255
    name = "a" * 245 + ".onnx"
    with atomic_path(tmp_path / name) as tmp:
        assert len(os.fsencode(tmp.name)) == 255
        tmp.write_bytes(b"graph")
    assert os.listdir(tmp_path) == [name]



def test_interrupt_right_after_the_temporary_file_is_made_leaves_nothing(tmp_path: Path, monkeypatch) -> None:
    """A Ctrl-C that lands the moment the temporary file exists, before its name is back in the writer's
    hands (the window the interrupt fuzzer hit: ``mkstemp`` made the file, the interrupt came before it
    returned, and a ``.model_000003.pt.*.tmp.pt`` stayed behind) still interrupts and leaves no file."""
    import signal

    real_open = os.open

    def open_then_interrupted(file, flags, *args, **kwargs):
        fd = real_open(file, flags, *args, **kwargs)
        if flags & os.O_CREAT and ".tmp" in os.fspath(file):
            os.kill(os.getpid(), signal.SIGINT)  # KeyboardInterrupt at the next bytecode
        return fd

    monkeypatch.setattr(os, "open", open_then_interrupted)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            write_atomic(tmp_path / "model_000003.pt", b"state")
    finally:
        signal.signal(signal.SIGINT, previous)
    assert os.listdir(tmp_path) == []
