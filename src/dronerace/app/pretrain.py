"""``dronerace pretrain-encoder``: train the depth encoder and draw its held-out samples."""

from __future__ import annotations

from pathlib import Path

from dronerace.app.plots import sample_grid, save_png
from dronerace.learn.config import PretrainCfg
from dronerace.learn.pretrain import pretrain_encoder

SAMPLES_PNG = "samples.png"
"""File in the output folder: held-out depth / collision target / reconstruction, one row each."""
DPI = 100
"""Resolution of ``samples.png`` (dots per inch)."""


def pretrain(cfg: PretrainCfg, out_dir: Path, device: str = "cpu") -> Path:
    """Run :func:`dronerace.learn.pretrain.pretrain_encoder` into ``out_dir``, then write
    ``samples.png`` beside ``encoder.pt`` and ``metrics.json``; returns the weight file."""
    run = pretrain_encoder(cfg, out_dir, device)
    save_png(sample_grid(run.depth, run.collision, run.reconstruction), Path(out_dir) / SAMPLES_PNG, DPI)
    return run.weights
