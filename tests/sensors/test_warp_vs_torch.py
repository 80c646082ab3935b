"""The Warp renderer equals the PyTorch oracle; BVH lifecycle, thread split and determinism."""

from __future__ import annotations

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from sensor_scenes import MAX_DEPTH, one_prim_scene, random_poses, random_scene

from dronerace.sensors.camera import DepthCamera, render_depth
from dronerace.sensors.config import Backend, BvhUpdate, CameraCfg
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


@pytest.mark.parametrize("mode", [BvhUpdate.REBUILD, BvhUpdate.REFIT])
def test_announced_change_updates_only_those_envs(mode, device):
    scene = random_scene(3, 12, 4).to(device)
    pos, quat = (t.to(device) for t in random_poses(3, 4))
    cam = DepthCamera(CameraCfg(width=32, height=18, bvh_update=mode))
    before = cam.render(scene, pos, quat)
    bvh = cam._warp.bvh
    # move env 1's primitives 3 m closer and hide one of env 2's; env 0 untouched
    moved = scene.select(torch.tensor([1, 2], device=device))
    moved.pos_w[0] -= torch.tensor([3.0, 0.0, 0.0], device=device)
    moved.active[1, :4] = False
    scene.assign(torch.tensor([1, 2], device=device), moved)
    stale = cam.render(scene, pos, quat)
    assert torch.equal(stale, before)  # unannounced in-place edits are not seen (documented)
    after = cam.render(scene, pos, quat, changed_env_ids=torch.tensor([1, 2], device=device))
    assert cam._warp.bvh is bvh  # updated in place, not reallocated
    assert torch.equal(after[0], before[0])
    assert not torch.equal(after[1], before[1])
    assert (after - _oracle(scene, pos, quat)).abs().max() <= TOL
    cam.close()


def test_unchanged_scene_does_no_bvh_work(monkeypatch):
    scene = random_scene(2, 8, 5)
    pos, quat = random_poses(2, 5)
    cam = DepthCamera(CameraCfg(width=8, height=4))
    cam.render(scene, pos, quat)
    calls = []
    monkeypatch.setattr(type(cam._warp.bvh), "rebuild", lambda self, *a: calls.append("rebuild"))
    monkeypatch.setattr(type(cam._warp.bvh), "refit", lambda self: calls.append("refit"))
    for _ in range(3):
        cam.render(scene, pos, quat)
    assert calls == []
    cam.scene_changed(torch.tensor([1]))
    cam.render(scene, pos, quat)
    assert calls == ["rebuild"]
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
