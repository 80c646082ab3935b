"""``dronerace track show``: a top and a side view of a track file, a shipped track or a random level."""

from __future__ import annotations

from pathlib import Path

import torch

from dronerace.app.plots import save_png, track_views
from dronerace.atomic import check_output_folder, check_suffix
from dronerace.cfg import show
from dronerace.errors import DroneraceError
from dronerace.evaluate.replays import slug
from dronerace.world.levels import LEVELS, load_level, random_world
from dronerace.world.tracks import list_tracks, load_track

DPI = 110
"""Resolution of the saved PNG (dots per inch)."""


def show_track(file: str | None, level: int | None, seed: int, out: Path | None) -> Path:
    """Save a PNG with a top and a side view of a track file / shipped track, or of a random
    level-N world drawn with ``seed``. Returns the PNG path (default ``<name>.png`` in the cwd, or
    in ``out`` when that is a folder; the name made safe by :func:`slug`, so that a track name
    such as ``/etc/x`` or ``../x`` never writes outside that folder). An ``out`` file not ending in
    ``.png`` is refused before the track is drawn (``--out policy.pt`` overwrote a checkpoint with the
    image)."""
    if (file is None) == (level is None):
        raise DroneraceError("track show: give either a track file/name or a level (not both)")
    if file is not None:
        spec = load_track(file)
        world, name = spec.to_world(1), spec.name
        title = f"{spec.name}: {spec.description}" if spec.description else spec.name
    else:
        if level not in LEVELS:
            raise DroneraceError(f"unknown difficulty level {show(level, 60)}; choose one of "
                                 f"{', '.join(map(str, LEVELS))} (shipped tracks: {', '.join(list_tracks())})")
        cfg = load_level(level)
        world = random_world(cfg, 1, torch.Generator().manual_seed(seed), "cpu")
        name, title = f"level{level}_seed{seed}", f"{cfg.description} (seed {seed})"
    default = f"{slug(name)}.png"  # the name comes from the track file: never a path
    out = Path(out) if out is not None else Path.cwd() / default
    if out.is_dir():  # --out DIR: the default file name inside it
        out = out / default
    check_suffix(out, (".png",), "--out", "track show writes a PNG image")
    check_output_folder(out, "--out")
    return save_png(track_views(world, title), out, DPI)
