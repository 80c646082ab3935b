"""Exact box contact and clearance against brute-force point sampling on random configurations.

The drone box surface is sampled on a grid of spacing <= SPACING, so every surface point lies
within RHO = SPACING / sqrt(2) of a sample. For a primitive P with exact SDF f (1-Lipschitz) and
the sampled minimum m = min f(samples):

* a sample with f < 0, or P's centre inside the box, proves contact;
* contact implies m <= RHO or P inside the box (a surface point inside P has a sample within RHO);
* apart, the true distance d = min over the box surface of f, so d <= m <= d + RHO.

So the only configurations where sampling cannot decide are contacts with m in (0, RHO]: the
test accepts those (and counts them) instead of pretending the sampling is exact.
"""

from __future__ import annotations

import math

import torch
from collision_scenes import random_one_prim_scene, random_quat

from dronerace.sim.frames import quat_rotate, quat_rotate_inv
from dronerace.world._geom import point_box_sd
from dronerace.world.collision import collision_info
from dronerace.world.config import DroneBox
from dronerace.world.distance import drone_clearance, signed_distance
from dronerace.world.scene import Scene

SPACING = 0.006
BOX = DroneBox()


def _surface_samples(box: DroneBox) -> tuple[torch.Tensor, float]:
    """Grid points on the 6 faces, body frame, and their covering radius."""
    h = box.half_extents
    grids = [torch.linspace(-x, x, math.ceil(2 * x / SPACING) + 1) for x in h]
    faces = []
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        a, b = torch.meshgrid(grids[j], grids[k], indexing="ij")
        for sign in (-1.0, 1.0):
            p = torch.zeros(a.numel(), 3)
            p[:, i], p[:, j], p[:, k] = sign * h[i], a.flatten(), b.flatten()
            faces.append(p)
    step = max(2 * x / (len(g) - 1) for x, g in zip(h, grids))
    return torch.cat(faces) + torch.tensor(box.center_b), step / math.sqrt(2)


def _sampled(scene: Scene, pos: torch.Tensor, quat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, float]:
    pts, rho = _surface_samples(BOX)
    n = scene.num_envs
    pts_w = quat_rotate(quat[:, None], pts[None].expand(n, -1, -1)) + pos[:, None]
    m = signed_distance(scene, pts_w).amin(-1)
    centre_b = quat_rotate_inv(quat, scene.pos_w[:, 0] - pos) - torch.tensor(BOX.center_b)
    inside = point_box_sd(centre_b, torch.tensor(BOX.half_extents)) <= 0
    return m, inside, rho


def _near_contact(scene: Scene, pos: torch.Tensor, quat: torch.Tensor) -> Scene:
    """Slide each primitive along the line to the box until the clearance is within ~0.5 mm of 0."""
    far = scene.pos_w.clone()
    lo, hi = torch.zeros(scene.num_envs, 1), torch.full((scene.num_envs, 1), 1.0)
    for _ in range(13):  # bisection on the fraction of the way from the box centre to far
        mid = 0.5 * (lo + hi)
        scene.pos_w[:, 0] = pos + mid * (far[:, 0] - pos)
        touching = collision_info(scene, pos, quat, BOX).hit
        lo, hi = torch.where(touching[:, None], mid, lo), torch.where(touching[:, None], hi, mid)
    scene.pos_w[:, 0] = pos + torch.where(torch.arange(scene.num_envs)[:, None] % 2 == 0, lo, hi) \
        * (far[:, 0] - pos)
    return scene


def _check_against_samples(scene: Scene, pos: torch.Tensor, quat: torch.Tensor) -> int:
    hit = collision_info(scene, pos, quat, BOX).hit
    d = drone_clearance(scene, pos, quat, BOX)
    m, inside, rho = _sampled(scene, pos, quat)
    assert not (~hit & ((m < 0) | inside)).any(), "sampling proves a contact the exact test missed"
    assert not (hit & ~((m <= rho) | inside)).any(), "contact reported far from any sampled contact"
    assert (hit == (d <= 0)).all(), "clearance sign disagrees with the contact test"
    apart = ~hit
    torch.testing.assert_close(m[apart].clamp_max(d[apart] + rho), m[apart], atol=1e-6, rtol=0)
    assert (m[apart] >= d[apart] - 1e-6).all(), "a sample is closer than the exact distance"
    return int((hit & (m > 0) & ~inside).sum())


def test_random_configs_agree_with_sampling():
    gen = torch.Generator().manual_seed(7)
    n = 160
    scene = random_one_prim_scene(n, gen)
    pos, quat = (torch.rand(n, 3, generator=gen) - 0.5) * 0.1, random_quat(n, gen)
    hit = collision_info(scene, pos, quat, BOX).hit
    assert 0.2 * n < hit.sum() < 0.8 * n  # both outcomes are exercised, for every kind
    for k in range(4):
        assert hit[scene.kind[:, 0] == k].any() and (~hit[scene.kind[:, 0] == k]).any()
    undecided = _check_against_samples(scene, pos, quat)
    assert undecided <= 0.05 * n


def test_nearly_touching_configs_agree_with_sampling():
    gen = torch.Generator().manual_seed(8)
    n = 80
    scene = random_one_prim_scene(n, gen, spread=1.0)
    pos, quat = torch.zeros(n, 3), random_quat(n, gen)
    scene = _near_contact(scene, pos, quat)
    d = drone_clearance(scene, pos, quat, BOX)
    assert (d.abs() < 1e-3).float().mean() > 0.9  # really near contact, on both sides
    assert (d > 0).any() and (d <= 0).any()
    _check_against_samples(scene, pos, quat)
