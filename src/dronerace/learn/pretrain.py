"""``dronerace pretrain-encoder``: generate (depth, collision image) pairs and train the DCE VAE.

Data: random track segments of every difficulty level (``world.levels``), one camera per env
placed along the track -- on a random segment between consecutive waypoints, near the line,
looking roughly along it -- so the images contain gates, trees and walls. The target is the
collision image of the same camera (:mod:`dronerace.learn.collision_image`).

Loss (aerial-gym-dce.md §2.3, ntnu-arl/sevae): per image the sum over pixels of the squared error
between sigmoid(logits) and the target, counted only where the target is > 0, averaged over the
batch; plus the KL divergence to N(0, I) weighted by beta * 64 / (H * W).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import torch
from torch import Tensor
from tqdm import tqdm

from dronerace.atomic import write_atomic
from dronerace.cfg import show, to_dict
from dronerace.env.config import EnvCfg, load_env_cfg
from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.collision_image import inflate_scene
from dronerace.learn.config import PretrainCfg
from dronerace.learn.encoder import LATENT_DIM, VAE, save_dce
from dronerace.learn.models import init_parameters
from dronerace.sensors.camera import render_depth
from dronerace.sensors.config import CameraCfg
from dronerace.sim.device import resolve_device
from dronerace.sim.frames import quat_from_euler
from dronerace.world.levels import load_level, random_world

LEVELS = (1, 2, 3, 4)
NUM_SAMPLES = 6
"""Held-out pairs a run hands back for a look (the command draws them as ``samples.png``)."""


@dataclass
class Pretrained:
    """What a pretraining run wrote and a few held-out samples to look at (all on the CPU)."""

    weights: Path
    """the encoder weight file (``OUT/encoder.pt``)."""
    depth: Tensor
    """(B, 1, H, W) in [0, 1]: held-out normalized depth images."""
    collision: Tensor
    """(B, 1, H, W) in [0, 1]: their collision targets."""
    reconstruction: Tensor
    """(B, 1, H, W) in [0, 1]: the trained VAE's decoding of the latent mean of ``depth``."""


@torch.inference_mode(False)  # grad on, whatever an interrupted earlier call left (learn/train.py, train)
@torch.enable_grad()
def pretrain_encoder(cfg: PretrainCfg, out_dir: Path, device: str = "cpu") -> Pretrained:
    """Train the DCE for the camera and drone of an env preset (``cfg.profile``); returns the weight
    file and :data:`NUM_SAMPLES` held-out samples with their reconstructions.

    Args:
        cfg: the run's settings (:class:`~dronerace.learn.config.PretrainCfg`, validated when built).
        out_dir: gets ``encoder.pt`` (load with ``encoder.weights=...``) and ``metrics.json``.
        device: torch device.
    """
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise DroneraceError(f"--out {out_dir}: exists and is not a folder")
    device = str(resolve_device(device))
    env = _profile_env(cfg.profile)
    camera = env.camera
    radius = env.drone_box.radius if cfg.robot_radius is None else cfg.robot_radius
    gen = torch.Generator(device).manual_seed(cfg.seed)
    num_holdout = max(1, math.ceil(cfg.holdout_fraction * cfg.num_images))
    train_x, train_y = generate_pairs(cfg.num_images, camera, radius, gen, device, cfg.scenes_per_batch, "train")
    test_x, test_y = generate_pairs(num_holdout, camera, radius, gen, device, cfg.scenes_per_batch, "held-out")
    vae = VAE(camera.height, camera.width).to(device)
    init_parameters(vae, gen)
    optimizer = torch.optim.Adam(vae.parameters(), lr=cfg.learning_rate)
    kl_weight = cfg.beta * LATENT_DIM / (camera.height * camera.width)
    steps = cfg.epochs * math.ceil(cfg.num_images / cfg.batch_size)
    settings = f"beta {cfg.beta:g}, learning rate {cfg.learning_rate:g}"
    bar = tqdm(total=steps, desc="pretrain-encoder", unit="step", dynamic_ncols=True)
    for _ in range(cfg.epochs):
        vae.train()
        for idx in torch.randperm(cfg.num_images, generator=gen, device=device).split(cfg.batch_size):
            x, y = train_x[idx].float(), train_y[idx].float()
            logits, mean, logvar = vae(x, gen)
            recon, kl = dce_loss(logits, y, mean, logvar)
            loss = recon + kl_weight * kl
            if not bool(torch.isfinite(loss)):
                bar.close()
                raise DroneraceError(f"pretrain-encoder diverged at step {bar.n + 1}: the loss is {loss.item()} "
                                     f"({settings}); nothing was written to {out_dir}; lower beta or "
                                     "learning_rate")
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            bar.update(1)
            bar.set_postfix(loss=f"{loss.item():.3f}", refresh=False)
    bar.close()
    if not all(bool(torch.isfinite(t).all()) for t in vae.parameters()):
        raise DroneraceError(f"pretrain-encoder diverged: the weights are not finite ({settings}); nothing was "
                             f"written to {out_dir}")
    metrics = evaluate(vae, test_x, test_y, cfg.batch_size, float(train_y.float().mean()))
    metrics |= to_dict(cfg) | {"resolution": [camera.height, camera.width], "num_holdout": num_holdout,
                               "kl_weight": kl_weight, "robot_radius": radius}
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DroneraceError(f"--out {out_dir}: cannot write the encoder ({exc.strerror or exc})") from None
    # atomic writes: a full disk is a WriteError naming the file and leaves any older file whole
    path = save_dce(vae.cpu(), out_dir / "encoder.pt", {"beta": cfg.beta, "profile": cfg.profile})
    write_atomic(out_dir / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    depth = test_x[:NUM_SAMPLES].float().cpu()
    vae.eval()
    with torch.no_grad():
        recon = torch.sigmoid(vae.img_decoder(vae.encoder(depth)[0]))
    return Pretrained(path, depth, test_y[:NUM_SAMPLES].float().cpu(), recon)


def dce_loss(logits: Tensor, target: Tensor, mean: Tensor, logvar: Tensor) -> tuple[Tensor, Tensor]:
    """Masked reconstruction and KL terms, each a scalar.

    Args:
        logits: (B, 1, H, W) decoder output. target: (B, 1, H, W) collision image in [0, 1].
        mean, logvar: (B, 64) latent posterior.

    Returns:
        recon: batch mean of sum_pixels [target > 0] (sigmoid(logits) - target)^2;
        kl: batch mean of KL(N(mean, exp(logvar)) || N(0, I)).
    """
    mask = (target > 0).float()
    recon = ((torch.sigmoid(logits) - target).square() * mask).flatten(1).sum(1).mean()
    kl = (-0.5 * (1.0 + logvar - mean.square() - logvar.exp()).sum(1)).mean()
    return recon, kl


def generate_pairs(num: int, camera: CameraCfg, robot_radius: float, gen: torch.Generator, device: str,
                   scenes_per_batch: int, label: str) -> tuple[Tensor, Tensor]:
    """(num, 1, H, W) depth and collision images (float16) from random scenes of every level."""
    depth = torch.empty(num, 1, camera.height, camera.width, dtype=torch.float16, device=device)
    collision = torch.empty_like(depth)
    levels = [load_level(level) for level in LEVELS]
    done, batch = 0, 0
    bar = tqdm(total=num, desc=f"rendering {label} pairs", unit="img", dynamic_ncols=True)
    while done < num:
        world = random_world(levels[batch % len(levels)], scenes_per_batch, gen, device)
        pos_w, quat_w = camera_poses(world.waypoints.pos_w, gen)
        img = render_depth(world.scene, pos_w, quat_w, camera)
        target = render_depth(inflate_scene(world.scene, robot_radius), pos_w, quat_w, camera)
        keep = (img.flatten(1).amax(1) > 0).nonzero().squeeze(-1)[:num - done]  # drop cameras inside a solid
        k = keep.numel()
        depth[done:done + k], collision[done:done + k] = img[keep].half(), target[keep].half()
        done, batch = done + k, batch + 1
        bar.update(k)
    bar.close()
    return depth, collision


def camera_poses(waypoints_w: Tensor, gen: torch.Generator) -> tuple[Tensor, Tensor]:
    """One camera per env along its track.

    On a random segment i -> i+1: position = lerp at U(0, 1) + N(0, 0.7 m) per axis; optical axis
    toward waypoint i+1, then yaw and pitch += U(-0.35, 0.35) rad, roll U(-0.3, 0.3) rad.

    Args:
        waypoints_w: (N, G, 3) m, world frame.

    Returns:
        cam_pos_w (N, 3) m and cam_quat_w (N, 4) (w, x, y, z), camera (x = optical axis) -> world.
    """
    n, g, _ = waypoints_w.shape
    dev = waypoints_w.device
    rows = torch.arange(n, device=dev)
    seg = torch.randint(0, g - 1, (n,), generator=gen, device=dev)
    start, end = waypoints_w[rows, seg], waypoints_w[rows, seg + 1]
    frac = torch.rand(n, 1, generator=gen, device=dev)
    pos = start + frac * (end - start) + 0.7 * torch.randn(n, 3, generator=gen, device=dev)
    look = end - pos
    yaw = torch.atan2(look[:, 1], look[:, 0])
    pitch = -torch.atan2(look[:, 2], look[:, :2].norm(dim=-1))  # R = Rz Ry Rx: x axis z = -sin(pitch)
    noise = torch.rand(n, 3, generator=gen, device=dev) * 2.0 - 1.0
    quat = quat_from_euler(0.3 * noise[:, 0], pitch + 0.35 * noise[:, 1], yaw + 0.35 * noise[:, 2])
    return pos, quat


@torch.no_grad()
def evaluate(vae: VAE, depth: Tensor, collision: Tensor, batch_size: int, constant: float) -> dict[str, float]:
    """Held-out per-pixel MSE with the latent mean (masked to target > 0, and unmasked), next to
    the masked MSE of predicting ``constant`` (the training targets' mean) everywhere."""
    vae.eval()
    sq_masked = sq_all = sq_const = n_masked = 0.0
    for x, y in zip(depth.split(batch_size), collision.split(batch_size)):
        x, y = x.float(), y.float()
        mean, _ = vae.encoder(x)
        err = (torch.sigmoid(vae.img_decoder(mean)) - y).square()
        mask = (y > 0).float()
        sq_masked += float((err * mask).sum())
        sq_const += float(((y - constant).square() * mask).sum())
        n_masked += float(mask.sum())
        sq_all += float(err.sum())
    n_masked = max(n_masked, 1.0)
    return {"heldout_mse_masked": sq_masked / n_masked, "heldout_mse": sq_all / collision.numel(),
            "heldout_mse_masked_constant_baseline": sq_const / n_masked}


def _profile_env(profile: str) -> EnvCfg:
    cfg = load_env_cfg(profile)
    if not cfg.obs.camera:
        raise ConfigError(f"pretrain-encoder: profile {show(profile, 60)} renders no depth (obs.camera is false)")
    return cfg
