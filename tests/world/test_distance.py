"""Point signed distances (hand values) and the drone-box clearance (pruning, bounds, errors).

The clearance is checked against brute-force sampling in test_collision_bruteforce.py and
against hand-computed gaps in test_collision_pairs.py.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from collision_scenes import (
    IDENTITY,
    euler_quat,
    poses,
    prim_scene,
    random_one_prim_scene,
    random_quat,
)

from dronerace.world.collision import box_pose, collision_info
from dronerace.world.config import DroneBox
from dronerace.world.distance import drone_clearance, signed_distance
from dronerace.world.scene import Kind, Scene, Tag

CASES = [
    # kind, pos, quat, size, point, distance
    (Kind.BOX, (0, 0, 0), IDENTITY, (0.5, 0.25, 0.25), (1.0, 0.0, 0.0), 0.5),
    (Kind.BOX, (0, 0, 0), IDENTITY, (0.5, 0.25, 0.25), (0.0, 0.0, 0.0), -0.25),
    (Kind.BOX, (0, 0, 0), IDENTITY, (0.5, 0.25, 0.25), (1.0, 0.75, 0.0), math.sqrt(0.5)),
    (Kind.BOX, (0, 0, 0), euler_quat(yaw=math.pi / 2), (0.5, 0.25, 0.25), (0.0, 1.0, 0.0), 0.5),
    (Kind.CAPSULE, (0, 0, 0), IDENTITY, (0.1, 0.5, 0.0), (0.0, 0.0, 1.0), 0.4),
    (Kind.CAPSULE, (0, 0, 0), IDENTITY, (0.1, 0.5, 0.0), (0.3, 0.0, 0.2), 0.2),
    (Kind.CAPSULE, (0, 0, 0), IDENTITY, (0.1, 0.5, 0.0), (0.0, 0.0, 0.0), -0.1),
    (Kind.CAPSULE, (1, 2, 3), euler_quat(pitch=math.pi / 2), (0.1, 0.5, 0.0), (2.0, 2.0, 3.0), 0.4),
    (Kind.CYLINDER, (0, 0, 0), IDENTITY, (0.2, 0.3, 0.0), (0.5, 0.0, 0.0), 0.3),
    (Kind.CYLINDER, (0, 0, 0), IDENTITY, (0.2, 0.3, 0.0), (0.5, 0.0, 0.7), 0.5),
    (Kind.CYLINDER, (0, 0, 0), IDENTITY, (0.2, 0.3, 0.0), (0.0, 0.0, 0.0), -0.2),
    (Kind.CYLINDER, (0, 0, 0), IDENTITY, (0.2, 0.3, 0.0), (0.1, 0.0, 0.25), -0.05),
    (Kind.SPHERE, (1, 1, 1), IDENTITY, (0.3, 0.0, 0.0), (1.0, 1.0, 2.0), 0.7),
]


@pytest.mark.parametrize("kind, pos, quat, size, point, expected", CASES)
def test_point_sdf_hand_values(kind, pos, quat, size, point, expected):
    scene = prim_scene([(kind, pos, quat, size)])
    got = signed_distance(scene, torch.tensor([[point]]))
    assert float(got) == pytest.approx(expected, abs=1e-6)


def test_nearest_primitive_ground_and_inactive():
    far = (Kind.SPHERE, (5.0, 0.0, 0.0), IDENTITY, (1.0, 0.0, 0.0))
    near = (Kind.SPHERE, (0.0, 0.0, 2.0), IDENTITY, (0.5, 0.0, 0.0))
    scene = prim_scene([far, near], n=2, ground_z=-0.5)
    scene.active[1, 1] = False
    pts = torch.zeros(2, 1, 3)
    assert signed_distance(scene, pts)[:, 0].tolist() == pytest.approx([1.5, 4.0])
    assert signed_distance(scene, pts, ground=True)[:, 0].tolist() == pytest.approx([0.5, 0.5])
    scene.active[:] = False
    assert torch.isinf(signed_distance(scene, pts)).all()
    assert torch.isinf(signed_distance(prim_scene([], n=2), pts)).all()


def test_clearance_with_many_primitives_is_the_min_over_each_alone():
    # exactness of the pruning: never drops the nearest primitive
    gen = torch.Generator().manual_seed(11)
    n = 24
    scene = Scene.cat([random_one_prim_scene(n, gen, spread=1.2) for _ in range(6)])
    scene.active &= torch.rand(n, 6, generator=gen) < 0.8
    pos, quat = 0.1 * torch.randn(n, 3, generator=gen), random_quat(n, gen)
    got = drone_clearance(scene, pos, quat)
    single = []
    for p in range(6):
        one = Scene(kind=scene.kind[:, p:p + 1], pos_w=scene.pos_w[:, p:p + 1],
                    quat_w=scene.quat_w[:, p:p + 1], size=scene.size[:, p:p + 1],
                    active=scene.active[:, p:p + 1], tag=scene.tag[:, p:p + 1], ground_z=scene.ground_z)
        single.append(drone_clearance(one, pos, quat))
    torch.testing.assert_close(got, torch.stack(single, -1).amin(-1))
    assert ((got <= 0) == collision_info(scene, pos, quat).hit).all()


def test_clearance_is_bracketed_by_the_centre_sdf():
    gen = torch.Generator().manual_seed(12)
    n = 40
    scene = random_one_prim_scene(n, gen, spread=1.0)
    pos, quat = torch.zeros(n, 3), random_quat(n, gen)
    box = DroneBox()
    d = drone_clearance(scene, pos, quat, box)
    centre, _ = box_pose(pos, quat, box, torch.float32)
    sdf = signed_distance(scene, centre.unsqueeze(1))[:, 0]
    assert (d <= sdf + 1e-6).all() and (d >= sdf - box.radius - 1e-6).all()


def test_clearance_of_invalid_pose_is_nan_and_empty_scene_inf():
    scene = prim_scene([(Kind.SPHERE, (1.0, 0.0, 0.0), IDENTITY, (0.1, 0.0, 0.0))], n=3)
    pos = torch.tensor([[0.0, 0.0, 0.0], [math.nan, 0.0, 0.0], [0.0, 0.0, 0.0]])
    d = drone_clearance(scene, pos, torch.tensor([IDENTITY, IDENTITY, (0.0, 0.0, 0.0, 0.0)]))
    assert math.isfinite(float(d[0])) and torch.isnan(d[1:]).all()
    assert torch.isinf(drone_clearance(prim_scene([], n=1), *poses(((0.0, 0.0, 0.0), IDENTITY)))).all()


@pytest.mark.parametrize("call, message", [
    (lambda s: signed_distance(s, torch.zeros(2, 3)), r"points_w must have shape \(2, K, 3\)"),
    (lambda s: signed_distance(s, torch.zeros(3, 1, 3)), r"points_w must have shape \(2, K, 3\)"),
    (lambda s: drone_clearance(s, torch.zeros(2, 3), torch.zeros(2, 3)), r"quat_w must have shape \(2, 4\)"),
    (lambda s: drone_clearance(s, torch.zeros(2, 3, dtype=torch.int32), torch.zeros(2, 4)),
     "pos_w must be a floating-point tensor"),
])
def test_bad_inputs_raise_clear_errors(call, message):
    with pytest.raises(ValueError, match=message):
        call(prim_scene([(Kind.SPHERE, (1.0, 0.0, 0.0), IDENTITY, (0.1, 0.0, 0.0))], n=2))


def _spheres(centres: list[tuple[float, float, float]], radius: float = 0.5, active: list[bool] | None = None) -> Scene:
    scene = Scene.empty(1, len(centres))
    scene.kind[:] = Kind.SPHERE
    scene.tag[:] = Tag.TRACK
    scene.pos_w[0] = torch.tensor(centres)
    scene.size[..., 0] = radius
    scene.active[0] = torch.tensor(active if active is not None else [True] * len(centres))
    return scene


def test_nearest_primitives_hand_values_and_padding():
    from dronerace.world.distance import nearest_primitives

    # spheres of radius 0.5 at 5, 2, 9 and 3 m (the last one inactive) from the origin
    scene = _spheres([(5, 0, 0), (0, 2, 0), (0, 0, 9), (3, 0, 0)], active=[True, True, True, False])
    origin = torch.zeros(1, 3)
    sd, idx = nearest_primitives(scene, origin, 2)
    assert sd.tolist() == [[1.5, 4.5]] and idx.tolist() == [[1, 0]]
    sd, idx = nearest_primitives(scene, origin, 5)  # more than there are: +inf slots
    assert sd[0, :3].tolist() == [1.5, 4.5, 8.5] and bool(torch.isinf(sd[0, 3:]).all())
    sd, _ = nearest_primitives(Scene.empty(2, 0), torch.zeros(2, 3), 3)
    assert sd.shape == (2, 3) and bool(torch.isinf(sd).all())
    scene.tag[0, 1] = Tag.GATE  # skipping a tag: the next nearest moves up
    sd, idx = nearest_primitives(scene, origin, 2, skip_tag=Tag.GATE)
    assert sd.tolist() == [[4.5, 8.5]] and idx.tolist() == [[0, 2]]


def test_nearest_primitives_agree_with_the_full_sdf_on_random_scenes():
    """Property: the candidate pruning never changes the k smallest distances (random boxes and capsules)."""
    from dronerace.world.distance import _prim_sdf, nearest_primitives

    g = torch.Generator().manual_seed(4)
    n, p, k = 16, 60, 6
    scene = Scene.empty(n, p)
    scene.kind[:] = torch.randint(0, 4, (n, p), generator=g)
    scene.pos_w[:] = 10 * torch.rand(n, p, 3, generator=g) - 5
    scene.quat_w[:] = torch.nn.functional.normalize(torch.randn(n, p, 4, generator=g), dim=-1)
    scene.size[:] = 0.1 + 2 * torch.rand(n, p, 3, generator=g)
    scene.active[:] = torch.rand(n, p, generator=g) < 0.8
    scene.tag[:] = torch.randint(0, 5, (n, p), generator=g)
    points = 4 * torch.rand(n, 3, generator=g) - 2
    sd, idx = nearest_primitives(scene, points, k, skip_tag=Tag.GATE)
    full = _prim_sdf(dataclasses.replace(scene, active=scene.active & (scene.tag != Tag.GATE)),
                     points.unsqueeze(1))[:, 0]
    torch.testing.assert_close(sd, full.sort(1).values[:, :k])
    torch.testing.assert_close(full.gather(1, idx), sd)
