"""The Warp renderer equals the PyTorch oracle; tile culling, scene updates, thread split and determinism."""

from __future__ import annotations

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from sensor_scenes import MAX_DEPTH, one_prim_scene, random_poses, random_scene

from dronerace.sensors.camera import DepthCamera, render_depth
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.world.scene import Kind, Scene

TOL = 1e-3 / MAX_DEPTH  # 1 mm before normalisation
CFG = CameraCfg(width=32, height=18)


def _oracle(scene: Scene, pos, quat, cfg: CameraCfg = CFG) -> torch.Tensor:
    return render_depth(scene, pos, quat, CameraCfg(**{**vars(cfg), "backend": Backend.TORCH}))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_warp_matches_oracle_on_random_scenes(seed, device):
    scene = random_scene(4, 24, seed).to(device)
    pos, quat = (t.to(device) for t in random_poses(4, seed))
    warp = render_depth(scene, pos, quat, CFG)
    ref = _oracle(scene, pos, quat)
    assert (ref < 1.0).float().mean() > 0.3  # the scenes are not empty views
    assert (warp - ref).abs().max() <= TOL


def test_thread_split_and_repeat_are_deterministic():
    scene = random_scene(5, 16, 7)
    pos, quat = random_poses(5, 7)
    one = render_depth(scene, pos, quat, CameraCfg(width=24, height=12, cpu_threads=1))
    cam = DepthCamera(CameraCfg(width=24, height=12, cpu_threads=3))
    two = cam.render(scene, pos, quat)
    assert torch.equal(one, two) and torch.equal(two, cam.render(scene, pos, quat))
    cam.close()


def test_assigned_envs_are_repacked_in_place(device):
    scene = random_scene(3, 12, 4).to(device)
    pos, quat = (t.to(device) for t in random_poses(3, 4))
    cam = DepthCamera(CameraCfg(width=32, height=18))
    before = cam.render(scene, pos, quat)
    warp = cam._warp
    # move env 1's primitives 3 m closer and hide one of env 2's; env 0 untouched
    moved = scene.select(torch.tensor([1, 2], device=device))
    moved.pos_w[0] -= torch.tensor([3.0, 0.0, 0.0], device=device)
    moved.active[1, :4] = False
    scene.assign(torch.tensor([1, 2], device=device), moved)
    after = cam.render(scene, pos, quat)
    assert cam._warp is warp  # updated in place, not rebuilt
    assert torch.equal(after[0], before[0])
    assert not torch.equal(after[1], before[1])
    assert (after - _oracle(scene, pos, quat)).abs().max() <= TOL
    cam.close()


def test_unchanged_scene_does_no_repacking(monkeypatch):
    scene = random_scene(2, 8, 5)
    pos, quat = random_poses(2, 5)
    cam = DepthCamera(CameraCfg(width=8, height=4))
    cam.render(scene, pos, quat)
    calls = []
    update = type(cam._warp).update
    monkeypatch.setattr(type(cam._warp), "update", lambda self, ids, prims: calls.append(ids.tolist())
                        or update(self, ids, prims))
    for _ in range(3):
        cam.render(scene, pos, quat)
    assert calls == []
    # an assign is seen through the scene's edit log: only the overwritten envs are re-packed
    scene.assign(torch.tensor([1]), random_scene(1, 8, 6))
    cam.render(scene, pos, quat)
    assert calls == [[1]]
    cam.render(scene, pos, quat)
    assert calls == [[1]]  # and once only
    cam.close()


def test_new_scene_object_rebuilds_and_empty_scene_works():
    cam = DepthCamera(CameraCfg(width=8, height=4))
    pos, quat = random_poses(2, 0)
    wall = one_prim_scene(Kind.BOX, (5.5, 0.0, 0.0), (0.5, 50.0, 50.0), num_envs=2)
    near = cam.render(wall, torch.zeros(2, 3), quat * 0 + torch.tensor([1.0, 0, 0, 0]))
    assert (near == 0.25).all()
    assert (cam.render(Scene.empty(2, 0), pos, quat) == 1.0).all()
    cam.close()


def test_non_finite_pose_in_one_env_leaves_others_intact():
    scene = random_scene(3, 10, 9)
    pos, quat = random_poses(3, 9)
    clean = render_depth(scene, pos, quat, CFG)
    pos[1] = float("nan")
    dirty = render_depth(scene, pos, quat, CFG)
    assert torch.equal(dirty[0], clean[0]) and torch.equal(dirty[2], clean[2])


_unit = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(kind=st.sampled_from(list(Kind)), pos=st.tuples(st.floats(-2.0, 12.0), _unit, _unit),
       quat=st.tuples(_unit, _unit, _unit, _unit).filter(lambda q: sum(c * c for c in q) > 0.1),
       size=st.tuples(st.floats(0.02, 2.0), st.floats(0.0, 2.0), st.floats(0.02, 2.0)))
def test_property_single_primitive_agrees(kind, pos, quat, size):
    """Any one primitive, any pose (camera possibly inside it): Warp = oracle within 1 mm."""
    scene = one_prim_scene(kind, pos, size, quat=quat)
    cam_q = torch.tensor([[1.0, 0.0, 0.0, 0.0]])
    cfg = CameraCfg(width=12, height=8, hfov_deg=100.0)
    warp = render_depth(scene, torch.zeros(1, 3), cam_q, cfg)
    assert (warp - _oracle(scene, torch.zeros(1, 3), cam_q, cfg)).abs().max() <= TOL


def test_tile_planes_hand_computed():
    from dronerace.sensors.depth_warp import tile_planes, tile_size

    planes = tile_planes(torch.tensor([0.75, 0.25, -0.25]), 2, 1)
    # tile 0 holds slopes 0.75 and 0.25: lower plane y >= 0.25 x, upper plane y <= 0.75 x
    lo, hi = 1 / (1 + 0.25**2) ** 0.5, 1 / (1 + 0.75**2) ** 0.5
    expected = [(-0.25 * lo, lo, 0.0), (0.75 * hi, -hi, 0.0), (0.25 * lo, lo, 0.0), (-0.25 * lo, -lo, 0.0)]
    assert torch.allclose(torch.tensor(planes), torch.tensor(expected))
    assert tile_size(18, 32) == 4 and tile_size(270, 480) == 15


@pytest.mark.parametrize(("width", "height"), [(37, 11), (200, 120)])
def test_tiles_that_do_not_divide_the_image(width, height):
    scene = random_scene(2, 20, 3)
    pos, quat = random_poses(2, 3)
    cfg = CameraCfg(width=width, height=height)
    assert (render_depth(scene, pos, quat, cfg) - _oracle(scene, pos, quat, cfg)).abs().max() <= TOL


def test_overflowing_tile_list_falls_back_to_every_slot(monkeypatch):
    import dronerace.sensors.depth_warp as depth_warp

    scene = random_scene(3, 40, 6)
    pos, quat = random_poses(3, 6)
    full = render_depth(scene, pos, quat, CFG)
    monkeypatch.setattr(depth_warp, "TILE_CAPACITY", 2)  # most tiles now hold more than 2
    cam = DepthCamera(CFG)
    tight = cam.render(scene, pos, quat)
    assert int(cam._warp._tiles[-1].numpy().max()) > 2
    assert torch.equal(tight, full)
    cam.close()
