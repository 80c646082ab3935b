"""eval --record and dronerace replay: the recorded episodes, the viewer page, its errors, a real browser."""

import csv
import errno
import json
import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from dronerace.app.evaluate import evaluate
from dronerace.app.replay import export_replay
from dronerace.cli import main
from dronerace.errors import DroneraceError
from dronerace.evaluate.replays import REPLAY_DIR, load_replay, replay_episodes
from dronerace.evaluate.rollout import _depth_u8

H, W, S = 9, 16, 10  # the depth preset's image and the 250 Hz / 25 Hz substeps


def _eval(track: Path, out: Path, preset: str, record: int) -> Path:
    return evaluate(policy="scripted", out_dir=out, quick=True, seed=3, episodes=2, track=str(track),
                    preset=preset, progress=False, record=record)


@pytest.fixture(scope="module")
def depth_run(tiny_track, tmp_path_factory) -> Path:
    """The scripted pilot on the tiny track with the 16x9 depth camera, both episodes recorded."""
    return _eval(tiny_track, tmp_path_factory.mktemp("depth"), "depth", record=2)


@pytest.fixture(scope="module")
def state_run(tiny_track, tmp_path_factory) -> Path:
    """No camera; --record 5 asks for more episodes than the case has (2)."""
    return _eval(tiny_track, tmp_path_factory.mktemp("state"), "state", record=5)


def _rows(run: Path) -> dict[int, dict]:
    with (run / "episodes.csv").open() as f:
        return {int(r["env"]): r for r in csv.DictReader(f)}


def test_replay_episodes_round_robin() -> None:
    assert replay_episodes(5, num_envs=2, episodes_per_env=3) == [(0, 0), (1, 0), (0, 1), (1, 1), (0, 2)]
    assert replay_episodes(9, num_envs=2, episodes_per_env=1) == [(0, 0), (1, 0)]
    assert replay_episodes(0, num_envs=2, episodes_per_env=1) == []


def test_depth_frames_are_quantized_and_subsampled() -> None:
    depth = torch.linspace(0, 1, 270 * 480).reshape(1, 1, 270, 480).expand(3, 1, 270, 480)
    frames = _depth_u8(TensorDict({"depth": depth}, batch_size=[3]), 2)
    assert frames.shape == (2, 34, 60) and frames.dtype == torch.uint8  # stride 8: at most 64 px wide
    assert frames[0, 0, 0] == 0 and frames[0, -1, -1] == round(255 * float(depth[0, 0, 264, 472]))
    assert _depth_u8(TensorDict({"depth": depth}, batch_size=[3]), 0).shape == (0, 34, 60)  # none left flying
    assert _depth_u8(TensorDict({}, batch_size=[3]), 2) is None  # no camera


def test_recording_contents(depth_run: Path) -> None:
    files = sorted((depth_run / REPLAY_DIR).glob("*.npz"))
    assert [f.stem for f in files] == ["custom-tiny-env0-ep0", "custom-tiny-env1-ep0"]
    rows = _rows(depth_run)
    for f in files:
        r = load_replay(f)
        row = rows[r.env]
        t = int(row["steps"])
        assert (r.suite, r.case, r.policy, r.index) == ("custom", "tiny", "scripted", 0)
        assert (r.termination, r.crash_with, r.gates_passed) == (row["termination"], row["crash_with"],
                                                                 int(row["gates_passed"]))
        assert r.pos_w.shape == (t, S, 3) and r.quat_w.shape == (t, S, 4) and r.speed.shape == (t, S)
        assert r.actions.shape == (t, 4) and np.abs(r.actions).max() <= 1.0
        assert r.depth.shape == (t, H, W) and r.depth.dtype == np.uint8
        assert r.depth.min() < 255  # the gates and the box are in view
        assert r.gates.shape == (t,) and r.gates[-1] == r.gates_passed
        assert r.step_dt == pytest.approx(0.04)
        assert float(r.speed.max()) == pytest.approx(float(row["speed_max"]), abs=1e-5) or r.termination == "crashed"
        np.testing.assert_allclose(np.linalg.norm(r.quat_w, axis=-1), 1.0, atol=1e-5)
        # the scene: two gates of 4 bars plus the track's box; the 3 waypoints and the dummy one 10 m on
        assert r.prim_tag.tolist() == [0] * 8 + [4] and r.prim_pos_w.shape == (9, 3)
        assert r.wp_pos_w[:, 0].tolist() == [0, 5, 10, 20] and r.wp_gate.tolist() == [False, True, True, False]
        assert r.wp_size.shape == (4, 2) and r.ground_z == -np.inf
        crashed = r.termination == "crashed"
        assert np.isfinite(r.crash_point_w).all() == crashed
        if crashed:  # the crash point is a substep pose of the last step
            assert np.min(np.linalg.norm(r.pos_w[-1] - r.crash_point_w, axis=-1)) == 0.0
    assert {load_replay(f).termination for f in files} == {"crashed", "finished"}


def test_recording_without_camera_and_capped_count(state_run: Path) -> None:
    files = sorted((state_run / REPLAY_DIR).glob("*.npz"))
    assert len(files) == 2  # --record 5, but the case has 2 episodes
    assert all(load_replay(f).depth is None for f in files)
    assert "depth" not in np.load(files[0]).files


def test_recording_size_bound(depth_run: Path) -> None:
    """The bound of docs/evaluation.md: per step at most S * 32 + 24 + H * W bytes, plus the scene."""
    for f in (depth_run / REPLAY_DIR).glob("*.npz"):
        r = load_replay(f)
        t, p, g = len(r.actions), len(r.prim_kind), len(r.wp_gate)
        bound = t * (S * 32 + 24 + H * W) + p * 42 + g * 37 + 2048
        assert f.stat().st_size <= bound


def test_recording_leaves_the_results_unchanged(depth_run: Path, tiny_track: Path, tmp_path: Path) -> None:
    plain = _eval(tiny_track, tmp_path, "depth", record=0)
    assert (plain / "summary.json").read_bytes() == (depth_run / "summary.json").read_bytes()
    assert (plain / "episodes.csv").read_bytes() == (depth_run / "episodes.csv").read_bytes()
    assert not (plain / REPLAY_DIR).exists()
    assert "Replays" not in (plain / "report.html").read_text()


def test_report_links_every_replay(depth_run: Path) -> None:
    hrefs = re.findall(r'href="([^"]+)"', (depth_run / "report.html").read_text())
    assert hrefs == ["replays/custom-tiny-env0-ep0.html", "replays/custom-tiny-env1-ep0.html"]
    assert all((depth_run / h).is_file() for h in hrefs)


class _Loads(HTMLParser):
    """Every src/href of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.refs += [v for k, v in attrs if k in ("src", "href") and v]


@pytest.mark.parametrize("run", ["depth_run", "state_run"])
def test_html_is_self_contained(run: str, request) -> None:
    page = (request.getfixturevalue(run) / REPLAY_DIR / "custom-tiny-env0-ep0.html").read_text()
    parser = _Loads()
    parser.feed(page)
    assert parser.refs == []
    assert "http://" not in page and "https://" not in page and "//cdn" not in page
    data = json.loads(re.search(r'<script id="replay-data" type="application/json">(.*?)</script>', page,
                                re.S).group(1))
    assert (data["H"], data["W"]) == ((H, W) if run == "depth_run" else (0, 0))


def test_cli_list_and_write(depth_run: Path, tmp_path: Path, capsys) -> None:
    assert main(["replay", str(depth_run), "--list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [ln.split("\t")[:2] for ln in lines] == [["custom-tiny-env0-ep0", "custom/tiny"],
                                                     ["custom-tiny-env1-ep0", "custom/tiny"]]
    assert any("crashed (gate)" in ln for ln in lines) and any("finished" in ln for ln in lines)
    out = tmp_path / "one.html"
    assert main(["replay", str(depth_run), "--episode", "custom-tiny-env1-ep0", "--out", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    assert out.read_text() == (depth_run / REPLAY_DIR / "custom-tiny-env1-ep0.html").read_text()
    assert export_replay(depth_run) == depth_run / REPLAY_DIR / "custom-tiny-env0-ep0.html"  # default: first


def _bad_inputs(depth_run: Path, tmp: Path) -> dict[str, tuple[list[str], str]]:
    (tmp / "empty").mkdir()
    (tmp / "corrupt" / REPLAY_DIR).mkdir(parents=True)
    (tmp / "corrupt" / REPLAY_DIR / "x.npz").write_bytes(b"not a zip file")
    d = str(depth_run)
    return {
        "missing dir": (["replay", str(tmp / "nope")], "is not a directory"),
        "no recordings": (["replay", str(tmp / "empty"), "--list"], "holds no recorded episodes"),
        "unknown episode": (["replay", d, "--episode", "custom-tiny-env7-ep0"], "no episode 'custom-tiny-env7-ep0'"),
        "output is a directory": (["replay", d, "--out", str(tmp / "page.html")], "cannot write"),
        "output not a page": (["replay", d, "--out", str(tmp / "model.pt"), "--video", str(tmp / "v.gif")],
                              "model.pt: the file name must end in .html or .htm (the viewer is a web page)"),
        "output dir missing": (["replay", d, "--out", str(tmp / "no" / "x.html")], "cannot write"),
        "corrupt file": (["replay", str(tmp / "corrupt"), "--list"], "cannot read the replay file"),
    }


@pytest.mark.parametrize("case", ["missing dir", "no recordings", "unknown episode", "output is a directory",
                                  "output not a page", "output dir missing", "corrupt file"])
def test_replay_errors_are_one_line(case: str, depth_run: Path, tmp_path: Path, capsys) -> None:
    """"output not a page" was found by the fuzzer: `--out model.pt` overwrote the file with the page."""
    (tmp_path / "page.html").mkdir()
    (tmp_path / "model.pt").write_bytes(b"a checkpoint")
    argv, message = _bad_inputs(depth_run, tmp_path)[case]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: ") and message in err and err.count("\n") == 1
    assert (tmp_path / "model.pt").read_bytes() == b"a checkpoint" and not (tmp_path / "v.gif").exists()


def test_negative_record_is_refused(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["eval", "--record", "-1"])
    assert exc.value.code == 2 and "--record" in capsys.readouterr().err
    with pytest.raises(DroneraceError, match="--record must be >= 0"):
        evaluate(policy="scripted", record=-1)


# ---------------------------------------------------------------- videos


def test_gif_has_one_frame_per_step_with_the_drone_and_the_depth(depth_run: Path, tmp_path: Path, capsys) -> None:
    from PIL import Image

    from dronerace.sensors.chase import DRONE_RGB, ChaseCfg

    out = tmp_path / "ep.gif"
    assert main(["replay", str(depth_run), "--episode", "custom-tiny-env1-ep0", "--video", str(out)]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    assert not (tmp_path / "ep.html").exists()
    steps = load_replay(depth_run / REPLAY_DIR / "custom-tiny-env1-ep0.npz").actions.shape[0]
    chase = ChaseCfg()
    with Image.open(out) as im:
        assert im.n_frames == steps
        assert im.size == (chase.width + round(W * chase.height / H), chase.height)  # 256 + 16 * 144 / 9
        frame = np.asarray(im.convert("RGB"))
    assert (frame[:, : chase.width] == DRONE_RGB).all(-1).sum() >= 9  # the drone's 5x5 marker, in view


def test_mp4_video(depth_run: Path, tmp_path: Path) -> None:
    ffmpeg = pytest.importorskip("imageio_ffmpeg")
    from dronerace.app.replay import export_video

    out = export_video(depth_run, "custom-tiny-env0-ep0", tmp_path / "ep.mp4")
    frames, _ = ffmpeg.count_frames_and_secs(str(out))
    assert frames == load_replay(depth_run / REPLAY_DIR / "custom-tiny-env0-ep0.npz").actions.shape[0]


def test_video_errors(depth_run: Path, tmp_path: Path, monkeypatch, capsys) -> None:
    import sys

    from dronerace.app.replay import export_video

    with pytest.raises(DroneraceError, match="must end in .mp4 or .gif"):
        export_video(depth_run, None, tmp_path / "ep.avi")
    assert main(["replay", str(depth_run), "--video", str(tmp_path / "no" / "ep.gif")]) == 2
    assert f"--video {tmp_path}/no/ep.gif: the folder {tmp_path}/no does not exist\n" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # as if the video extra were not installed
    with pytest.raises(DroneraceError, match=r"needs imageio-ffmpeg \(pip install 'dronerace\[video\]'\)"):
        export_video(depth_run, None, tmp_path / "ep.mp4")


@pytest.mark.parametrize("video, message", [
    ("{long}ep.txt", "...: the file name must end in .mp4 or .gif"),
    ("{long}ep.gif", "... does not exist"),
    ("{name}.gif", "...: cannot write the video (File name too long)"),
    ("/proc/ep.gif", "/proc/ep.gif: cannot write the video (No such file or directory)"),  # root may not either
])
def test_video_path_errors_are_one_short_line(video: str, message: str, depth_run: Path, long_path: str,
                                              tmp_path: Path, monkeypatch, capsys) -> None:
    """Issue 36: a very long --video path came back whole in the message (thousands of characters)."""
    monkeypatch.chdir(tmp_path)
    assert main(["replay", str(depth_run), "--video", video.format(long=long_path, name="v" * 5000)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: ") and message in err and err.count("\n") == 1 and len(err) < 500
    assert not any(tmp_path.iterdir())


def _fake_frames(counter: list[int]):
    """A renderer (``replay_frames``) that counts its calls and returns two tiny frames."""
    def render(replay, chase) -> np.ndarray:
        counter.append(1)
        return np.zeros((2, 4, 4, 3), np.uint8)
    return render


@pytest.mark.parametrize("failure", [OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)), KeyboardInterrupt()])
def test_a_failed_video_write_leaves_the_earlier_file(failure: BaseException, depth_run: Path, tmp_path: Path,
                                                      monkeypatch, capsys) -> None:
    """Issue 36: the video was written in place, so a full disk or a Ctrl-C mid-write left a cut file
    over a good one. Now the encoder writes a temporary file, removed on failure."""
    def failing_encoder(out: Path, frames: np.ndarray, fps: float) -> None:
        out.write_bytes(b"GIF89a half a video")
        raise failure

    monkeypatch.setattr("dronerace.app.replay.replay_frames", _fake_frames([]))
    monkeypatch.setattr("dronerace.evaluate.replay_video.write_gif", failing_encoder)
    out = tmp_path / "ep.gif"
    out.write_bytes(b"the good video")
    code = main(["replay", str(depth_run), "--video", str(out)])
    err = capsys.readouterr().err
    if isinstance(failure, OSError):
        assert code == 2 and err == f"dronerace: error: no space left on device writing {out}\n"
    else:
        assert code == 130 and err == "dronerace: interrupted\n"
    assert out.read_bytes() == b"the good video" and list(tmp_path.iterdir()) == [out]


@pytest.mark.parametrize("video, message", [
    ("{tmp}/folder.gif", "folder.gif is a directory; give a file name such as"),
    ("{tmp}/file/ep.gif", "--video {tmp}/file/ep.gif: the folder {tmp}/file does not exist"),
    ("{tmp}/{name}.gif", "...: cannot write the video (File name too long)"),
    ("/proc/ep.gif", "/proc/ep.gif: cannot write the video (No such file or directory)"),
])
def test_an_unwritable_video_path_fails_before_rendering(video: str, message: str, depth_run: Path,
                                                         tmp_path: Path, monkeypatch, capsys) -> None:
    """Issue 36: an unwritable --video path was found only once every frame was rendered."""
    (tmp_path / "folder.gif").mkdir()
    (tmp_path / "file").write_bytes(b"a file")
    renders: list[int] = []
    monkeypatch.setattr("dronerace.app.replay.replay_frames", _fake_frames(renders))
    assert main(["replay", str(depth_run), "--video", video.format(tmp=tmp_path, name="v" * 300)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dronerace: error: ") and message.format(tmp=tmp_path) in err and err.count("\n") == 1
    assert renders == [] and sorted(p.name for p in tmp_path.iterdir()) == ["file", "folder.gif"]
    assert not any((tmp_path / "folder.gif").iterdir())


# ---------------------------------------------------------------- a real browser


@pytest.fixture
def chromium() -> str:
    """Debian's chromium, or a skip."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium is not on PATH (apt-get install chromium)")
    return exe


def _headless(exe: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0",
                           "--window-size=1200,800", *args], capture_output=True, text=True, timeout=120)


@pytest.mark.browser
def test_viewer_in_headless_chromium(chromium: str, depth_run: Path, tmp_path: Path) -> None:
    from matplotlib.image import imread

    url = (depth_run / REPLAY_DIR / "custom-tiny-env0-ep0.html").resolve().as_uri()
    shots, drone = [], []
    for frag in ("t=0", "t=end"):
        shot = tmp_path / f"{frag[2:]}.png"
        run = _headless(chromium, f"--screenshot={shot}", f"{url}#{frag}")
        console = [ln for ln in run.stderr.splitlines() if ":CONSOLE" in ln]
        assert console == [], console  # no JS error, no console message at all
        shots.append(imread(shot)[..., :3])
        dom = _headless(chromium, "--dump-dom", f"{url}#{frag}").stdout
        assert 'data-ready="1"' in dom
        drone.append(re.search(r'<span id="drone-xy">([-\d.]+,[-\d.]+)</span>', dom).group(1))
    view = shots[0][100:650, 20:850]  # the 3D canvas
    assert (np.abs(view - 1.0).sum(-1) > 0.1).sum() > 2000  # not blank: many non-white pixels
    assert drone[0] != drone[1]  # the slider step moves the drone
    assert (np.abs(shots[0] - shots[1]).sum(-1) > 0.1).sum() > 500


@pytest.mark.parametrize("name", ["../../etc/passwd", "/abs/x", "..", ".", "", "a\x00b", "π" * 300, "n" * 300,
                                  "a\\b"])
def test_slug_is_a_safe_short_file_name(name, tmp_path):
    """Replay ids and per-track figure names are built from case/track names (issue: file names from
    user-controlled strings): a slug never leaves its folder, nor is it too long or not ASCII."""
    from dronerace.evaluate.replays import SLUG_MAX, slug

    s = slug(name)
    assert s and s.isascii() and len(s) <= SLUG_MAX and not s.startswith(".")
    assert "/" not in s and "\\" not in s and "\x00" not in s
    path = tmp_path / f"suite-{s}-env0-ep0.html"
    path.write_text("x")
    assert path.parent == tmp_path and path.exists()
    assert slug("kebab_obstacles") == "kebab_obstacles" and slug("level-3+x") == "level-3_x"
    assert slug("n" * 300) != slug("n" * 299 + "m")  # a cut name keeps a hash of the whole
