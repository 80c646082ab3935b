"""Both renderers against hand-computed depth images of single primitives and the ground."""

from __future__ import annotations

import math

import pytest
import torch
from sensor_scenes import MAX_DEPTH, identity_quat, one_prim_scene

from dronerace.sensors.camera import render_depth
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.sensors.pinhole import camera_pose_w, focal_px, ray_dirs_c
from dronerace.sim.frames import rot_y
from dronerace.world.scene import Kind, Scene

BACKENDS = [Backend.WARP, Backend.TORCH]


def _render(scene: Scene, backend: Backend, device, pos=None, quat=None, **cfg) -> torch.Tensor:
    n = scene.num_envs
    pos = torch.zeros(n, 3) if pos is None else pos
    quat = identity_quat(n) if quat is None else quat
    cfg = CameraCfg(**{"width": 16, "height": 9, "backend": backend, **cfg})
    out = render_depth(scene.to(device), pos.to(device), quat.to(device), cfg)
    assert out.dtype == torch.float32 and out.shape == (n, 1, cfg.height, cfg.width)
    return out.cpu()


@pytest.mark.parametrize("backend", BACKENDS)
def test_wall_gives_planar_depth_at_every_pixel(backend, device):
    # box face at x = 5 m covering the whole view: planar depth is 5 m even at the corners
    wall = one_prim_scene(Kind.BOX, (5.5, 0.0, 0.0), (0.5, 50.0, 50.0))
    out = _render(wall, backend, device)
    torch.testing.assert_close(out, torch.full_like(out, 5.0 / MAX_DEPTH))


@pytest.mark.parametrize("backend", BACKENDS)
def test_ground_seen_from_above(backend, device):
    # camera 2 m above the ground, optical axis straight down: planar depth 2 m everywhere
    s = Scene.empty(1, 0)
    s.ground_z[:] = 1.0
    pos = torch.tensor([[4.0, -3.0, 3.0]])
    down = rot_y(torch.tensor([math.pi / 2]))
    out = _render(s, backend, device, pos=pos, quat=down)
    torch.testing.assert_close(out, torch.full_like(out, 2.0 / MAX_DEPTH))


@pytest.mark.parametrize("backend", BACKENDS)
def test_ground_ahead_rows(backend, device):
    # level camera 1.5 m above ground: row j hits where z_c = -1.5 m, so depth = 1.5 / slope_j
    s = Scene.empty(1, 0)
    s.ground_z[:] = -1.5
    out = _render(s, backend, device, hfov_deg=90.0)
    dirs = ray_dirs_c(16, 9, focal_px(16, 90.0))
    slope = -dirs[:, 0, 2]
    expected = torch.where(slope > 0, (1.5 / slope / MAX_DEPTH).clamp_max(1.0), 1.0)
    torch.testing.assert_close(out[0, 0], expected.unsqueeze(1).expand(9, 16))
    assert (out[0, 0, :4] == 1.0).all()  # upper rows see the sky


@pytest.mark.parametrize("backend", BACKENDS)
def test_misses_and_max_depth_clip(backend, device):
    empty = Scene.empty(2, 3)
    assert (_render(empty, backend, device) == 1.0).all()
    far = one_prim_scene(Kind.BOX, (30.5, 0.0, 0.0), (0.5, 50.0, 50.0))
    assert (_render(far, backend, device) == 1.0).all()
    near = one_prim_scene(Kind.BOX, (19.5, 0.0, 0.0), (0.5, 50.0, 50.0))
    torch.testing.assert_close(_render(near, backend, device), torch.full((1, 1, 9, 16), 0.95))


@pytest.mark.parametrize("backend", BACKENDS)
def test_sphere_silhouette_and_centre(backend, device):
    # sphere of r = 1 at 6 m on the axis; pixel inside the disc iff its ray angle < asin(r / D)
    w = h = 21
    d, r = 6.0, 1.0
    s = one_prim_scene(Kind.SPHERE, (d, 0.0, 0.0), (r, 0.0, 0.0))
    out = _render(s, backend, device, width=w, height=h, hfov_deg=40.0)[0, 0]
    dirs = ray_dirs_c(w, h, focal_px(w, 40.0))
    angle = torch.acos(dirs[..., 0] / dirs.norm(dim=-1))
    half = math.asin(r / d)
    inside, outside = angle < half - 0.01, angle > half + 0.01
    assert inside.sum() > 20 and outside.sum() > 20
    assert (out[inside] < 1.0).all() and (out[outside] == 1.0).all()
    assert out[h // 2, w // 2] == pytest.approx((d - r) / MAX_DEPTH, abs=1e-6)
    # any hit pixel: planar depth = x of the first intersection of its ray with the sphere
    u = dirs / dirs.norm(dim=-1, keepdim=True)
    b = d * u[..., 0]
    t_ray = b - (b * b - (d * d - r * r)).clamp_min(0).sqrt()
    torch.testing.assert_close(out[inside], (t_ray * u[..., 0])[inside] / MAX_DEPTH, atol=2e-6, rtol=0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_cylinder_and_capsule_along_and_across_axis(backend, device):
    # vertical cylinder: the centre column sees its side at D - r
    cyl = one_prim_scene(Kind.CYLINDER, (8.0, 0.0, 0.0), (0.5, 3.0, 0.0))
    out = _render(cyl, backend, device, width=9, height=9)
    assert out[0, 0, 4, 4] == pytest.approx(7.5 / MAX_DEPTH, abs=1e-6)
    # cylinder lying along x (axis -> world x): the flat cap is a plane at D - hz
    along_x = (math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0)
    cap = one_prim_scene(Kind.CYLINDER, (8.0, 0.0, 0.0), (2.0, 1.0, 0.0), quat=along_x)
    out = _render(cap, backend, device, width=9, height=9, hfov_deg=20.0)
    torch.testing.assert_close(out[0, 0, 3:6, 3:6], torch.full((3, 3), 7.0 / MAX_DEPTH))
    # capsule along x: the hemispherical end is nearest at D - hz - r
    caps = one_prim_scene(Kind.CAPSULE, (8.0, 0.0, 0.0), (0.5, 1.0, 0.0), quat=along_x)
    out = _render(caps, backend, device, width=9, height=9, hfov_deg=20.0)
    assert out[0, 0, 4, 4] == pytest.approx(6.5 / MAX_DEPTH, abs=1e-6)
    assert out[0, 0, 0, 0] == 1.0


@pytest.mark.parametrize("backend", BACKENDS)
def test_rotated_box_edge_on(backend, device):
    # a cube yawed 45 deg shows its vertical edge nearest: D - h * sqrt(2) at the centre column
    yaw45 = (math.cos(math.pi / 8), 0.0, 0.0, math.sin(math.pi / 8))
    s = one_prim_scene(Kind.BOX, (10.0, 0.0, 0.0), (1.0, 1.0, 1.0), quat=yaw45)
    out = _render(s, backend, device, width=9, height=9, hfov_deg=10.0)
    assert out[0, 0, 4, 4] == pytest.approx((10.0 - math.sqrt(2)) / MAX_DEPTH, abs=1e-6)


@pytest.mark.parametrize("backend", BACKENDS)
def test_tilted_camera_sees_straight_ahead_point_below_centre(backend, device):
    # a small sphere straight ahead of the body appears tan(30 deg) * f px below the image centre
    w, h, hfov = 65, 65, 90.0
    tilt = torch.tensor([math.radians(30.0)])
    pos, quat = camera_pose_w(torch.zeros(1, 3), identity_quat(1), torch.zeros(1, 3), tilt)
    s = one_prim_scene(Kind.SPHERE, (10.0, 0.0, 0.0), (0.5, 0.0, 0.0))
    out = _render(s, backend, device, pos=pos, quat=quat, width=w, height=h, hfov_deg=hfov)[0, 0]
    rows, cols = torch.nonzero(out < 1.0, as_tuple=True)
    expected_row = h / 2 + math.tan(math.radians(30.0)) * focal_px(w, hfov) - 0.5
    assert rows.numel() > 0
    assert rows.float().mean() == pytest.approx(expected_row, abs=0.6)
    assert cols.float().mean() == pytest.approx(w // 2, abs=0.01)


@pytest.mark.parametrize("backend", BACKENDS)
def test_camera_inside_solid_or_below_ground_reads_zero(backend, device):
    inside = one_prim_scene(Kind.SPHERE, (0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    assert (_render(inside, backend, device) == 0.0).all()
    below = Scene.empty(1, 0)
    below.ground_z[:] = 1.0
    assert (_render(below, backend, device) == 0.0).all()


@pytest.mark.parametrize("backend", BACKENDS)
def test_inactive_primitives_and_other_envs_are_invisible(backend, device):
    wall = one_prim_scene(Kind.BOX, (5.5, 0.0, 0.0), (0.5, 50.0, 50.0), num_envs=3)
    wall.active[1] = False  # env 1: hidden wall
    wall.pos_w[2, 0] = torch.tensor([5.5, 200.0, 0.0])  # env 2: wall far to the side
    out = _render(wall, backend, device)
    assert (out[0] == 0.25).all()
    assert (out[1] == 1.0).all() and (out[2] == 1.0).all()
