"""Batching, inactive primitives, invalid poses, determinism and bad inputs of the collision API."""

from __future__ import annotations

import math

import pytest
import torch
from collision_scenes import (
    IDENTITY,
    poses,
    prim_scene,
    random_one_prim_scene,
    random_quat,
)

from dronerace.world.collision import (
    NO_HIT,
    collides_along,
    collision_info,
    drone_box_collides,
    out_of_bounds,
    sweep_resolution,
)
from dronerace.world.config import DroneBox
from dronerace.world.scene import Kind, Scene

TOUCHING_BALL = (Kind.SPHERE, (0.0, 0.0, 0.1), IDENTITY, (0.1, 0.0, 0.0))


def _random_batch(n: int, seed: int) -> tuple[Scene, torch.Tensor, torch.Tensor]:
    gen = torch.Generator().manual_seed(seed)
    scenes = [random_one_prim_scene(n, gen) for _ in range(5)]
    scene = Scene.cat(scenes)
    scene.active &= torch.rand(n, 5, generator=gen) < 0.7
    scene.ground_z[:] = -0.3 + 0.2 * torch.rand(n, generator=gen)
    return scene, 0.2 * torch.randn(n, 3, generator=gen), random_quat(n, gen)


def test_inactive_primitives_never_collide():
    scene = prim_scene([TOUCHING_BALL, TOUCHING_BALL], n=2)
    scene.active[1] = False
    info = collision_info(scene, *poses(((0.0, 0.0, 0.0), IDENTITY), ((0.0, 0.0, 0.0), IDENTITY)))
    assert info.hit.tolist() == [True, False] and info.prim.tolist() == [0, NO_HIT]


def test_each_env_matches_its_own_scene_alone():
    scene, pos, quat = _random_batch(12, seed=5)
    info = collision_info(scene, pos, quat)
    assert 0 < int(info.hit.sum()) < 12
    for i in range(12):
        ids = torch.tensor([i])
        alone = collision_info(scene.select(ids), pos[ids], quat[ids])
        assert alone.hit.item() == info.hit[i].item() and alone.prim.item() == info.prim[i].item()
        assert alone.ground.item() == info.ground[i].item()


def test_changing_one_env_leaves_the_others_unchanged():
    scene, pos, quat = _random_batch(8, seed=6)
    before = collision_info(scene, pos, quat)
    scene.pos_w[3] += 10.0
    pos2 = pos.clone()
    pos2[5] = math.nan
    after = collision_info(scene, pos2, quat)
    keep = torch.tensor([i not in (3, 5) for i in range(8)])
    for a, b in zip(before, after):
        assert torch.equal(a[keep], b[keep])


def test_invalid_pose_counts_as_contact_with_nothing():
    scene = prim_scene([], n=3)
    pos = torch.tensor([[0.0, 0.0, 0.0], [math.nan, 0.0, 0.0], [0.0, 0.0, 0.0]])
    quat = torch.tensor([IDENTITY, IDENTITY, (0.0, 0.0, 0.0, 0.0)])
    info = collision_info(scene, pos, quat)
    assert info.hit.tolist() == [False, True, True] and info.prim.tolist() == [NO_HIT] * 3
    seq_pos = pos.unsqueeze(1).repeat(1, 3, 1)
    seq_quat = quat.unsqueeze(1).repeat(1, 3, 1)
    prev = torch.zeros(3, 3)
    swept = collides_along(scene, seq_pos, seq_quat, prev, torch.tensor([IDENTITY] * 3))
    assert swept.hit.tolist() == [False, True, True]
    assert swept.first_substep.tolist() == [-1, 0, 0] and swept.prim.tolist() == [NO_HIT] * 3


def test_results_are_deterministic_on_cpu():
    scene, pos, quat = _random_batch(16, seed=9)
    seq = pos.unsqueeze(1) + torch.linspace(0, 0.3, 4).view(1, -1, 1)
    seq_q = quat.unsqueeze(1).expand(-1, 4, -1)
    a = collides_along(scene, seq, seq_q, pos, quat)
    b = collides_along(scene, seq, seq_q, pos, quat)
    for x, y in zip(a, b):
        assert torch.equal(x, y)
    assert torch.equal(drone_box_collides(scene, pos, quat), drone_box_collides(scene, pos, quat))


def test_custom_box():
    scene = prim_scene([(Kind.SPHERE, (0.0, 0.0, 0.3), IDENTITY, (0.1, 0.0, 0.0))])
    body = poses(((0.0, 0.0, 0.0), IDENTITY))
    assert not drone_box_collides(scene, *body).item()
    assert drone_box_collides(scene, *body, DroneBox(size=(0.1, 0.1, 0.1), center_b=(0.0, 0.0, 0.16))).item()


def test_non_tensor_input_is_a_type_error():
    with pytest.raises(TypeError, match="pos_w must be a torch.Tensor"):
        collision_info(prim_scene([TOUCHING_BALL], n=2), [[0.0] * 3] * 2, torch.zeros(2, 4))


def test_out_of_bounds_hand_values():
    lo = torch.tensor([[-20.0, -20.0, -40.0]]).expand(4, 3)
    hi = torch.tensor([[20.0, 20.0, 40.0]]).expand(4, 3)
    pos = torch.tensor([[0.0, 0.0, 0.0], [20.0, -20.0, 40.0], [20.01, 0.0, 0.0], [0.0, math.nan, 0.0]])
    assert out_of_bounds(pos, lo, hi).tolist() == [False, False, True, True]


@pytest.mark.parametrize("call, message", [
    (lambda s: collision_info(s, torch.zeros(3, 3), torch.zeros(2, 4)), r"pos_w must have shape \(2, 3\)"),
    (lambda s: collision_info(s, torch.zeros(2, 3), torch.zeros(2, 3)), r"quat_w must have shape \(2, 4\)"),
    (lambda s: collision_info(s, torch.zeros(2, 3, dtype=torch.long), torch.zeros(2, 4)),
     "pos_w must be a floating-point tensor"),
    (lambda s: collides_along(s, torch.zeros(2, 3), torch.zeros(2, 4), torch.zeros(2, 3), torch.zeros(2, 4)),
     r"pos_w must have shape \(2, S, 3\)"),
    (lambda s: collides_along(s, torch.zeros(2, 4, 3), torch.zeros(2, 5, 4), torch.zeros(2, 3),
                              torch.zeros(2, 4)), r"quat_w must have shape \(2, 4, 4\)"),
    (lambda s: collides_along(s, torch.zeros(2, 4, 3), torch.zeros(2, 4, 4), torch.zeros(2, 1, 3),
                              torch.zeros(2, 4)), r"prev_pos_w must have shape \(2, 3\)"),
    (lambda s: collides_along(s, torch.zeros(2, 4, 3), torch.zeros(2, 4, 4), torch.zeros(2, 3),
                              torch.zeros(2, 4), segments=0), "segments must be an integer >= 1"),
    (lambda s: collides_along(s, torch.zeros(2, 0, 3), torch.zeros(2, 0, 4), torch.zeros(2, 3),
                              torch.zeros(2, 4)), "at least one substep"),
    (lambda s: sweep_resolution(torch.zeros(2, 4, 3), torch.zeros(2, 4, 4), torch.zeros(3, 3),
                                torch.zeros(2, 4)), r"prev_pos_w must have shape \(2, 3\)"),
    (lambda s: out_of_bounds(torch.zeros(2, 3), torch.zeros(2, 2), torch.zeros(2, 3)),
     r"lo must have shape \(N, 3\)"),
])
def test_bad_inputs_raise_clear_errors(call, message):
    """Every public entry point validates shapes and dtypes before touching the data."""
    with pytest.raises(ValueError, match=message):
        call(prim_scene([TOUCHING_BALL], n=2))


def test_device_mismatch_is_reported():
    scene = prim_scene([TOUCHING_BALL], n=2)
    with pytest.raises(ValueError, match="pos_w is on meta but the scene is on cpu"):
        collision_info(scene, torch.zeros(2, 3, device="meta"), torch.zeros(2, 4))


def test_unknown_primitive_kind_is_reported():
    scene = prim_scene([TOUCHING_BALL])
    scene.kind[0, 0] = 7
    with pytest.raises(ValueError, match="scene.kind holds 7, not a Kind"):
        collision_info(scene, *poses(((0.0, 0.0, 0.0), IDENTITY)))
