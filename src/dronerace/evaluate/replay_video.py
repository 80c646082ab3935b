"""Replay videos: a recorded episode as MP4 or GIF, the chase view beside the depth frame the policy saw.

One frame per env step (the policy rate, 25 fps for the shipped configs): the chase view
(:class:`dronerace.sensors.chase.ChaseCamera`, the drone red, its next two gates green) of the
drone's pose after the step, re-rendered from the recorded scene, and to its right the recorded
depth frame (``eval --record`` keeps it as uint8, at most 64 px wide). GIFs are written with
Pillow (always installed, through matplotlib); MP4 needs ``imageio-ffmpeg`` (``pip install
dronerace[video]``), which ships its own ffmpeg binary.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from dronerace.errors import DroneraceError
from dronerace.evaluate.replays import Replay
from dronerace.sensors.chase import ChaseCamera, ChaseCfg, beside_depth, next_gate_marks
from dronerace.world.scene import Scene

FRAMES_PER_BATCH = 128
"""Frames ray-cast together (bounds the memory of long episodes)."""


def replay_scene(replay: Replay, copies: int) -> Scene:
    """The recorded episode's primitives and ground as a scene of ``copies`` identical envs."""
    def rows(x: np.ndarray, dtype: torch.dtype = torch.float32) -> torch.Tensor:
        t = torch.from_numpy(np.ascontiguousarray(x)).to(dtype)
        return t.unsqueeze(0).expand(copies, *t.shape).contiguous()

    p = replay.prim_kind.shape[0]
    return Scene(kind=rows(replay.prim_kind, torch.long), pos_w=rows(replay.prim_pos_w),
                 quat_w=rows(replay.prim_quat_w), size=rows(replay.prim_size),
                 active=torch.ones(copies, p, dtype=torch.bool), tag=rows(replay.prim_tag, torch.long),
                 ground_z=torch.full((copies,), replay.ground_z))


def replay_frames(replay: Replay, chase: ChaseCfg) -> np.ndarray:
    """Every env step's frame of a recorded episode.

    Returns:
        (T, H, W', 3) uint8 RGB: the chase view (H x chase.width) and, with a depth camera, the
        recorded depth frame scaled to height H beside it.
    """
    steps = replay.pos_w.shape[0]
    pos = torch.from_numpy(replay.pos_w[:, -1]).float()  # (T, 3) m, world: after each step
    quat = torch.from_numpy(replay.quat_w[:, -1]).float()
    wps = torch.from_numpy(replay.wp_pos_w).float().expand(steps, -1, -1)
    target = torch.from_numpy(replay.gates).long() + 1  # waypoint 0 is the start: the target after g gates is g + 1
    marks = next_gate_marks(wps, target)  # (T, 2, 3)
    frames = []
    camera = ChaseCamera(chase)
    scene = replay_scene(replay, min(FRAMES_PER_BATCH, steps))  # one scene object: packed once
    try:
        for lo in range(0, steps, FRAMES_PER_BATCH):
            sel = slice(lo, min(lo + FRAMES_PER_BATCH, steps))
            k = sel.stop - sel.start
            batch = scene if k == scene.num_envs else scene.select(torch.arange(k))
            image = camera.view(batch, pos[sel], quat[sel], marks_w=marks[sel])
            if replay.depth is not None:
                depth = torch.from_numpy(replay.depth[sel]).float().div(255.0).unsqueeze(1)
                image = beside_depth(image, depth)
            frames.append(image.numpy())
    finally:
        camera.close()
    return np.concatenate(frames)


def video_writer(suffix: str) -> Callable[[Path, np.ndarray, float], None]:
    """The writer (:func:`write_gif` or :func:`write_mp4`) of a video file ending in ``suffix``,
    asked for before the frames are rendered, so that a missing encoder is found at once.

    Raises:
        DroneraceError: ``.mp4`` without imageio-ffmpeg (the ``video`` extra).
    """
    if suffix.lower() == ".gif":
        return write_gif
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise DroneraceError("replay: --video *.mp4 needs imageio-ffmpeg (pip install 'dronerace[video]'); "
                             "a .gif needs nothing extra") from None
    return write_mp4


def write_gif(out: Path, frames: np.ndarray, fps: float) -> None:
    """Write ``frames`` ((T, H, W, 3) uint8 RGB) as a looping GIF at ``fps`` frames per second."""
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    images[0].save(out, save_all=True, append_images=images[1:], duration=round(1000.0 / fps), loop=0)


def write_mp4(out: Path, frames: np.ndarray, fps: float) -> None:
    """Write ``frames`` ((T, H, W, 3) uint8 RGB) as an H.264 MP4 at ``fps`` frames per second (needs
    imageio-ffmpeg, which :func:`video_writer` checks)."""
    import imageio_ffmpeg

    h, w = frames.shape[1:3]
    frames = np.pad(frames, ((0, 0), (0, h % 2), (0, w % 2), (0, 0)), mode="edge")  # yuv420p: even sizes
    writer = imageio_ffmpeg.write_frames(str(out), (frames.shape[2], frames.shape[1]), fps=fps,
                                         codec="libx264", macro_block_size=1, ffmpeg_log_level="error")
    writer.send(None)
    try:
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
    finally:
        writer.close()
