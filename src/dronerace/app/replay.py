"""``dronerace replay``: list the recorded episodes of an eval run directory, and write one of them
as the self-contained HTML viewer or as a video.

An episode is named by its id (``<suite>-<case>-env<E>-ep<K>``, the stem of its
``RUN_DIR/replays/<id>.npz``, :mod:`dronerace.evaluate.replays`); no id means the first one listed.
"""

from __future__ import annotations

import os
from pathlib import Path

from dronerace.atomic import atomic_path, check_output_folder, check_suffix
from dronerace.cfg import clip, show
from dronerace.errors import DroneraceError
from dronerace.evaluate.replay_html import write_replay_html
from dronerace.evaluate.replay_video import replay_frames, video_writer
from dronerace.evaluate.replays import REPLAY_DIR, load_replay
from dronerace.sensors.chase import ChaseCfg

VIDEO_SUFFIXES = (".mp4", ".gif")
"""The video formats, by file suffix."""
PAGE_SUFFIXES = (".html", ".htm")
"""The suffixes of a viewer page (``--out``)."""


def format_listing(run_dir: Path) -> str:
    """One line per recorded episode: id, case, outcome (``dronerace replay RUN_DIR --list``)."""
    lines = []
    for path in _replay_files(run_dir):
        r = load_replay(path)
        outcome = r.termination + (f" ({r.crash_with})" if r.termination == "crashed" else "")
        lines.append(f"{path.stem}\t{r.suite}/{r.case}\tepisode {r.index} on env {r.env}\t{outcome}, "
                     f"{r.gates_passed} gates, {r.actions.shape[0] * r.step_dt:.2f} s")
    return "\n".join(lines)


def export_replay(run_dir: Path, episode: str | None = None, out: Path | None = None) -> Path:
    """Write the viewer of one recorded episode of an eval run directory.

    Args:
        run_dir: an eval run directory with ``replays/*.npz`` (``dronerace eval --record N``).
        episode: episode id (``dronerace replay RUN_DIR --list``); None = the first one listed.
        out: the HTML file; default ``RUN_DIR/replays/<id>.html`` (where the report links to).

    Raises:
        DroneraceError: no such directory, no recordings, unknown episode, an ``out`` not ending in
            ``.html``, unwritable output.
    """
    if out is not None:
        check_page_path(out)
    path = _replay_path(Path(run_dir), episode)
    return write_replay_html(load_replay(path), Path(out) if out is not None else path.with_suffix(".html"))


def check_page_path(out: Path | str) -> None:
    """Refuse a viewer-page path that does not end in ``.html``: ``--out model.pt`` would overwrite a
    checkpoint (or any other file the user meant to keep) with a web page."""
    check_suffix(out, PAGE_SUFFIXES, "--out", "the viewer is a web page")


def export_video(run_dir: Path, episode: str | None, out: Path, chase: ChaseCfg | None = None) -> Path:
    """Write the video of one recorded episode of an eval run directory.

    Args:
        run_dir: an eval run directory with ``replays/*.npz`` (``dronerace eval --record N``).
        episode: episode id (``dronerace replay RUN_DIR --list``); None = the first one listed.
        out: the video file, ``.mp4`` or ``.gif``.
        chase: the chase camera (default :class:`ChaseCfg`).

    Raises:
        DroneraceError: an unknown suffix, no recordings, unknown episode, MP4 without
            imageio-ffmpeg, unwritable output (the messages cut a long path). Each is found before
            the frames are rendered, except a failed write (e.g. a full disk), which leaves any
            earlier file at ``out`` as it was: the video is written beside it and renamed over it.
    """
    out = Path(out)
    check_suffix(out, VIDEO_SUFFIXES, "--video", "the video is MP4 or GIF, by its suffix")
    check_output_folder(out, "--video")
    if os.path.isdir(out):  # False, not an OSError, for a name too long: the temporary file's message says it
        raise DroneraceError(f"replay: --video {clip(str(out))} is a directory; give a file name such as "
                             f"{clip(str(out / 'episode.gif'))}")
    replay = load_replay(_replay_path(Path(run_dir), episode))
    writer = video_writer(out.suffix)
    # the temporary file is made before the rendering: a folder that takes no file fails at once
    with atomic_path(out, "the video") as tmp:
        writer(tmp, replay_frames(replay, chase or ChaseCfg()), 1.0 / replay.step_dt)
    return out


def _replay_files(run_dir: Path) -> list[Path]:
    """The replay files of a run directory, sorted by name.

    Raises:
        DroneraceError: ``run_dir`` is not a directory, or it holds no recorded episode.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise DroneraceError(f"replay: {run_dir} is not a directory (give an eval run directory)")
    files = sorted((run_dir / REPLAY_DIR).glob("*.npz"))
    if not files:
        raise DroneraceError(f"replay: {run_dir} holds no recorded episodes (run `dronerace eval ... "
                             f"--record N --out {run_dir}` first)")
    return files


def _replay_path(run_dir: Path, episode: str | None) -> Path:
    """The file of episode id ``episode`` in a run directory; None = the first one (sorted by id).

    Raises:
        DroneraceError: no recordings, or an unknown episode id (the message lists the known ones).
    """
    files = _replay_files(run_dir)
    if episode is None:
        return files[0]
    by_id = {f.stem: f for f in files}
    if episode not in by_id:
        shown = ", ".join(list(by_id)[:10]) + (", ..." if len(by_id) > 10 else "")
        raise DroneraceError(f"replay: no episode {show(episode, 60)} in {run_dir} (known: {shown}; "
                             "see `dronerace replay RUN_DIR --list`)")
    return by_id[episode]
