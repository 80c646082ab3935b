"""atomic.check_output_folder: the one check behind every output option's "the folder does not exist"."""

from pathlib import Path

import pytest

from dronerace.atomic import check_output_folder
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
