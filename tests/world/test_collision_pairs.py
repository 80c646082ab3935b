"""Hand-computed contacts and clearances of the drone box against each primitive kind and the ground.

Each case places a primitive at a known gap g from the box (g < 0: overlap by |g|) and checks
``collision_info`` (contact iff g <= 0) and ``drone_clearance`` (= g where the value is exact).
"""

from __future__ import annotations

import math

import pytest
import torch
from collision_scenes import IDENTITY, euler_quat, poses, prim_scene

from dronerace.sim.frames import quat_from_axis_angle, rotmat_to_quat
from dronerace.world.collision import NO_HIT, collision_info
from dronerace.world.config import DroneBox
from dronerace.world.distance import drone_clearance
from dronerace.world.scene import Kind

GAPS = (-1e-3, 1e-3, 3e-2)
BOX = DroneBox()
HX, HY, TOP = 0.14345, 0.1619, 0.04  # default box: half x, half y, top face z (centre z 0.015)
EXACT_BOX = DroneBox(size=(0.5, 1.0, 0.25), center_b=(0.0, 0.0, 0.0))  # halves 0.25, 0.5, 0.125
R2 = math.sqrt(0.5)


def _check(kind: Kind, pos: tuple, quat: tuple, size: tuple, gap: float, box: DroneBox = BOX,
           exact_negative: bool = True, atol: float = 2e-6) -> None:
    scene = prim_scene([(kind, pos, quat, size)])
    body = poses(((0.0, 0.0, 0.0), IDENTITY))
    info = collision_info(scene, *body, box)
    assert bool(info.hit) == (gap <= 0)
    assert int(info.prim) == (0 if gap <= 0 else NO_HIT)
    assert not bool(info.ground)
    d = float(drone_clearance(scene, *body, box))
    if gap > 0 or exact_negative:
        assert d == pytest.approx(gap, abs=atol)
    else:
        assert d <= 0


@pytest.mark.parametrize("gap", GAPS + (0.0,))
def test_box_face_to_face(gap):
    # exactly representable sizes: g = 0 is an exact touch and counts as contact
    _check(Kind.BOX, (0.5 + gap, 0.0, 0.0), IDENTITY, (0.25, 0.25, 0.25), gap, EXACT_BOX, atol=1e-7)


def _skew_bar() -> tuple[torch.Tensor, torch.Tensor]:
    """A square bar whose lowest edge (direction (1, 0, -1)/sqrt2) crosses EXACT_BOX's edge
    (direction y, at x = 0.25, z = 0.125) at a right angle: their only separating axis is the
    edge-edge cross product w = (1, 0, 1)/sqrt2."""
    u1 = torch.tensor([R2, 0.0, -R2], dtype=torch.float64)
    w = torch.tensor([R2, 0.0, R2], dtype=torch.float64)
    v = torch.tensor([0.0, 1.0, 0.0], dtype=torch.float64)
    rot = torch.stack((u1, (w + v) * R2, (w - v) * R2), -1)
    return rot, w


@pytest.mark.parametrize("gap", GAPS)
def test_box_skew_edge_to_edge_needs_the_cross_axis(gap):
    rot, w = _skew_bar()
    half = torch.tensor([0.5, 0.05, 0.05], dtype=torch.float64)
    centre = torch.tensor([0.25, 0.0, 0.125], dtype=torch.float64) + (0.05 * math.sqrt(2) + gap) * w
    # the 6 face axes alone would call every one of these cases a contact
    a = torch.tensor(EXACT_BOX.half_extents, dtype=torch.float64)
    for axis in torch.cat((torch.eye(3, dtype=torch.float64), rot.T)):
        sep = (centre @ axis).abs() - (a * (axis).abs()).sum() - (half * (rot.T @ axis).abs()).sum()
        assert sep < 0
    _check(Kind.BOX, tuple(centre.tolist()), tuple(rotmat_to_quat(rot).tolist()), tuple(half.tolist()),
           gap, EXACT_BOX)


@pytest.mark.parametrize("tilt", (0.0, 1e-8, 1e-6, 1e-4, 1e-2))
@pytest.mark.parametrize("gap", (-1e-3, 1e-3))
def test_box_nearly_parallel_edges(tilt, gap):
    # bar along x whose lower-left edge is parallel to EXACT_BOX's edge (y = 0.5, z = 0.125) at
    # diagonal distance |gap|, then turned by `tilt` about the diagonal n through the contact:
    # the edges stay in parallel planes |gap| apart, so the distance stays exactly gap (an overlap's
    # depth is smaller: pushing along y separates them by |gap| / sqrt2 at tilt 0).
    n = torch.tensor([0.0, R2, R2], dtype=torch.float64)
    pivot = torch.tensor([0.0, 0.5, 0.125], dtype=torch.float64) + gap * n
    centre = pivot + torch.tensor([0.0, 0.05, 0.05], dtype=torch.float64)  # along n: fixed by the turn
    quat = quat_from_axis_angle(n, torch.tensor(tilt, dtype=torch.float64))
    _check(Kind.BOX, tuple(centre.tolist()), tuple(quat.tolist()), (1.0, 0.05, 0.05), gap, EXACT_BOX,
           exact_negative=False, atol=1e-6)


@pytest.mark.parametrize("gap", GAPS)
def test_sphere_on_face_and_corner(gap):
    _check(Kind.SPHERE, (0.02, -0.03, TOP + 0.1 + gap), IDENTITY, (0.1, 0.0, 0.0), gap)
    corner = torch.tensor([HX, HY, TOP])
    centre = corner + (0.1 + gap) * torch.ones(3) / math.sqrt(3)
    _check(Kind.SPHERE, tuple(centre.tolist()), IDENTITY, (0.1, 0.0, 0.0), gap)


@pytest.mark.parametrize("gap", GAPS)
def test_capsule_caps_and_side(gap):
    r, hl = 0.04, 0.3
    # end cap down onto the top face, axis vertical
    _check(Kind.CAPSULE, (0.05, 0.05, TOP + r + hl + gap), IDENTITY, (r, hl, 0.0), gap,
           exact_negative=False)
    # end cap into the front face, axis along x
    _check(Kind.CAPSULE, (HX + r + hl + gap, 0.1, 0.0), euler_quat(pitch=math.pi / 2), (r, hl, 0.0),
           gap, exact_negative=False)
    # side over the top face, axis along y (a branch above the drone)
    _check(Kind.CAPSULE, (0.0, 0.0, TOP + r + gap), euler_quat(roll=math.pi / 2), (r, hl, 0.0), gap,
           exact_negative=False)


@pytest.mark.parametrize("gap", GAPS)
def test_cylinder_cap_side_and_rim(gap):
    r, hh = 0.1, 0.2
    # flat cap over the top face
    _check(Kind.CYLINDER, (0.05, 0.02, TOP + hh + gap), IDENTITY, (r, hh, 0.0), gap, exact_negative=False)
    # side against the front face and against the vertical corner edge
    _check(Kind.CYLINDER, (HX + r + gap, 0.0, 0.0), IDENTITY, (r, hh, 0.0), gap, exact_negative=False)
    c = (HX + (r + gap) * R2, HY + (r + gap) * R2, 0.0)
    _check(Kind.CYLINDER, c, IDENTITY, (r, hh, 0.0), gap, exact_negative=False)
    # axis along x, back cap 1 cm behind the front face: the rim's lowest point is over the top face
    c = (HX - 0.01 + hh, 0.0, TOP + r + gap)
    _check(Kind.CYLINDER, c, euler_quat(pitch=math.pi / 2), (r, hh, 0.0), gap, exact_negative=False)


def test_cylinder_rim_to_edge():
    # back cap 3 mm in front of the front face, rim's lowest point 4 mm above the top-front edge
    r, hh = 0.1, 0.2
    _check(Kind.CYLINDER, (HX + 0.003 + hh, 0.0, TOP + r + 0.004), euler_quat(pitch=math.pi / 2),
           (r, hh, 0.0), 0.005)
    # rim 2 mm below the top face level: the cap faces the front face 3 mm away
    _check(Kind.CYLINDER, (HX + 0.003 + hh, 0.0, TOP + r - 0.002), euler_quat(pitch=math.pi / 2),
           (r, hh, 0.0), 0.003)


@pytest.mark.parametrize("gap", GAPS)
@pytest.mark.parametrize("roll, lowest", ((0.0, 0.01), (math.pi / 2, HY)))
def test_ground(gap, roll, lowest):
    scene = prim_scene([], ground_z=0.5)
    pos, quat = poses(((1.0, -2.0, 0.5 + lowest + gap), euler_quat(roll=roll)))
    info = collision_info(scene, pos, quat, BOX)
    assert bool(info.hit) == bool(info.ground) == (gap <= 0)
    assert int(info.prim) == NO_HIT
    assert float(drone_clearance(scene, pos, quat, BOX, ground=True)) == pytest.approx(gap, abs=2e-6)
    assert math.isinf(float(drone_clearance(scene, pos, quat, BOX)))


def test_prim_reports_lowest_touched_index():
    far = (Kind.SPHERE, (5.0, 0.0, 0.0), IDENTITY, (0.1, 0.0, 0.0))
    near = (Kind.SPHERE, (0.0, 0.0, 0.1), IDENTITY, (0.1, 0.0, 0.0))
    scene = prim_scene([far, near, near])
    info = collision_info(scene, *poses(((0.0, 0.0, 0.0), IDENTITY)))
    assert bool(info.hit) and int(info.prim) == 1
