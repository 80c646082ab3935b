"""Swept contact over the physics substeps: no tunnelling at 30 m/s, no false alarms beside."""

from __future__ import annotations

import math

import pytest
import torch
from collision_scenes import IDENTITY, euler_quat, prim_scene

from dronerace.sim.frames import (
    quat_from_axis_angle,
    quat_mul,
    quat_rotate,
    rotmat_to_quat,
)
from dronerace.world.collision import (
    GROUND,
    NO_HIT,
    collides_along,
    collision_info,
    sweep_resolution,
)
from dronerace.world.config import DroneBox
from dronerace.world.scene import Kind, Scene

DT, SUBSTEPS, SPEED = 0.004, 10, 30.0
STEP = SPEED * DT  # 0.12 m per substep
THIN = euler_quat(pitch=math.pi / 2)  # body z along world x: the 5 cm side leads
BOX = DroneBox()


def _flight(start: torch.Tensor, vel: torch.Tensor, quat: tuple = THIN, substeps: int = SUBSTEPS,
            dt: float = DT):
    """Straight flights. start, vel: (N, 3). Returns pos (N, S, 3), quat (N, S, 4), prev pos, prev quat."""
    n = start.shape[0]
    k = torch.arange(1, substeps + 1, dtype=torch.float32).view(1, -1, 1)
    pos = start.unsqueeze(1) + k * dt * vel.unsqueeze(1)
    q = torch.tensor(quat, dtype=torch.float32).expand(n, 4)
    return pos, q.unsqueeze(1).expand(n, substeps, 4).contiguous(), start, q.contiguous()


def _phases(x0: float, y: float = 0.0, z: float = 0.0, count: int = 24) -> torch.Tensor:
    """Start points along x covering one substep's worth of phase (so every alignment is tried)."""
    x = x0 + torch.arange(count, dtype=torch.float32) * (STEP / count) + 1e-4
    return torch.stack((x, torch.full_like(x, y), torch.full_like(x, z)), -1)


WALL = (Kind.BOX, (0.0, 0.0, 0.0), IDENTITY, (0.1, 1.0, 1.0))  # 0.2 m thick, x in [-0.1, 0.1]
BRANCH = (Kind.CAPSULE, (0.0, 0.0, 0.0), euler_quat(roll=math.pi / 2), (0.04, 1.0, 0.0))  # along y
SPHERE = (Kind.SPHERE, (0.0, 0.0, 0.0), IDENTITY, (0.1, 0.0, 0.0))
POLE = (Kind.CYLINDER, (0.0, 0.0, 0.0), IDENTITY, (0.05, 1.0, 0.0))  # vertical, r = 5 cm
# the pitched box spans +-0.1619 m in y and +-0.14345 m in z; offsets that leave a 5 cm gap
BESIDE = {"wall": (0.0, 1.0 + 0.1619 + 0.05, 0.0), "branch": (0.0, 0.0, 0.04 + 0.14345 + 0.05),
          "sphere": (0.0, 0.1 + 0.1619 + 0.05, 0.0), "pole": (0.0, 0.05 + 0.1619 + 0.05, 0.0)}
OBSTACLES = {"wall": WALL, "branch": BRANCH, "sphere": SPHERE, "pole": POLE}


@pytest.mark.parametrize("name", OBSTACLES)
def test_crossing_at_30_mps_is_detected_at_every_phase(name):
    start = _phases(-0.9)
    pos, quat, prev_pos, prev_quat = _flight(start, torch.tensor([[SPEED, 0.0, 0.0]]).expand(24, 3))
    scene = prim_scene([OBSTACLES[name]], n=24)
    hit = collides_along(scene, pos, quat, prev_pos, prev_quat)
    assert hit.hit.all() and (hit.prim == 0).all()
    # the box leads by 0.025 + 0.015 m in x; contact starts when its front reaches the obstacle
    front = {"wall": -0.1, "branch": -0.04, "sphere": -0.1, "pole": -0.05}[name]
    onset = front - 0.04
    expected = torch.ceil((onset - start[:, 0]) / STEP).long() - 1
    assert torch.equal(hit.first_substep, expected)


@pytest.mark.parametrize("name", OBSTACLES)
def test_passing_5cm_beside_is_not_a_contact(name):
    y, z = BESIDE[name][1], BESIDE[name][2]
    start = _phases(-0.9, y=y, z=z)
    pos, quat, prev_pos, prev_quat = _flight(start, torch.tensor([[SPEED, 0.0, 0.0]]).expand(24, 3))
    scene = prim_scene([OBSTACLES[name]], n=24)
    hit = collides_along(scene, pos, quat, prev_pos, prev_quat)
    assert not hit.hit.any()
    assert (hit.first_substep == -1).all() and (hit.prim == NO_HIT).all()


@pytest.mark.parametrize("name", ("wall", "branch"))
def test_straddling_substeps_are_caught_by_the_sweep(name):
    # 2 substeps over a 40 ms step at 30 m/s: 0.6 m apart, one pose before and one after the
    # obstacle, neither touching it. Without intermediate poses the crossing is missed.
    start = torch.tensor([[-0.9, 0.0, 0.0]])
    pos, quat, prev_pos, prev_quat = _flight(start, torch.tensor([[SPEED, 0.0, 0.0]]), substeps=2,
                                             dt=0.02)
    scene = prim_scene([OBSTACLES[name]])
    for k in range(2):
        assert not collision_info(scene, pos[:, k], quat[:, k]).hit.any()
    assert not collides_along(scene, pos, quat, prev_pos, prev_quat, segments=1).hit.any()
    segments = 16
    assert float(sweep_resolution(pos, quat, prev_pos, prev_quat, segments=segments)) < 0.05
    hit = collides_along(scene, pos, quat, prev_pos, prev_quat, segments=segments)
    assert bool(hit.hit) and int(hit.first_substep) == 1 and int(hit.prim) == 0


def test_thin_plate_between_two_substeps():
    # a 1 cm plate: the 10-substep flight straddles it, the default 4 segments catch it
    plate = (Kind.BOX, (0.0, 0.0, 0.0), IDENTITY, (0.005, 1.0, 1.0))
    # the box front leads the body origin by 0.04 m: 5 mm short of the plate at substep 1
    start = torch.tensor([[-0.005 - 0.04 - 0.005 - 2 * STEP, 0.0, 0.0]])
    pos, quat, prev_pos, prev_quat = _flight(start, torch.tensor([[SPEED, 0.0, 0.0]]))
    scene = prim_scene([plate])
    assert not collision_info(scene, pos[:, 1], quat[:, 1]).hit.any()
    assert not collision_info(scene, pos[:, 2], quat[:, 2]).hit.any()
    assert not collides_along(scene, pos, quat, prev_pos, prev_quat, segments=1).hit.any()
    hit = collides_along(scene, pos, quat, prev_pos, prev_quat)
    assert bool(hit.hit) and int(hit.first_substep) == 2


def _frame_with_axis(axis: torch.Tensor, column: int, gen: torch.Generator) -> torch.Tensor:
    """Random unit quaternions whose rotation maps local axis ``column`` onto ``axis`` (N, 3)."""
    other = torch.nn.functional.normalize(torch.randn(axis.shape, generator=gen), dim=-1)
    other = torch.nn.functional.normalize(other - (other * axis).sum(-1, keepdim=True) * axis, dim=-1)
    cols = [axis, other, torch.cross(axis, other, dim=-1)]
    cols = cols[-column:] + cols[:-column] if column else cols
    return rotmat_to_quat(torch.stack(cols, -1))


def test_guarantee_on_random_thin_plates_and_tumbling_drones():
    # random plates 2..20 mm thick, facing the flight direction within ~3 deg; the drone leads
    # with its 5 cm side, tumbles at up to 10 rad/s and flies at 30..45 m/s; the box centre's
    # path crosses each plate near its middle. sweep_resolution < 0.05 m must catch every one.
    gen = torch.Generator().manual_seed(3)
    n = 48
    direction = torch.nn.functional.normalize(torch.randn(n, 3, generator=gen), dim=-1)
    normal = torch.nn.functional.normalize(direction + 0.05 * torch.randn(n, 3, generator=gen), dim=-1)
    scene = Scene.empty(n, 1)
    scene.kind[:] = Kind.BOX
    scene.quat_w[:, 0] = _frame_with_axis(normal, 0, gen)
    scene.size[:, 0] = torch.tensor([0.001, 1.0, 1.0]) + torch.tensor([0.009, 0.0, 0.0]) \
        * torch.rand(n, 1, generator=gen)
    scene.active[:] = True
    speed = 30.0 + 15.0 * torch.rand(n, 1, generator=gen)
    rate_axis = torch.nn.functional.normalize(torch.randn(n, 3, generator=gen), dim=-1)
    rate = 10.0 * torch.rand(n, generator=gen)
    q0 = _frame_with_axis(direction, 2, gen)  # body z along the flight
    k = torch.arange(1, SUBSTEPS + 1, dtype=torch.float32)
    turn = quat_from_axis_angle(rate_axis.unsqueeze(1), rate.view(n, 1) * k.view(1, -1) * DT)
    quat = quat_mul(q0.unsqueeze(1).expand_as(turn), turn)
    cross_time = DT * (1.0 + 8.0 * torch.rand(n, 1, generator=gen))  # centre passes the plate centre
    t = torch.cat((torch.zeros(1), k * DT))
    centre_path = (t.view(1, -1) - cross_time).unsqueeze(-1) * (speed * direction).unsqueeze(1)
    q_all = torch.cat((q0.unsqueeze(1), quat), 1)
    body = centre_path - quat_rotate(q_all, torch.tensor(BOX.center_b).expand(n, SUBSTEPS + 1, 3))
    prev_pos, pos = body[:, 0], body[:, 1:]
    assert (sweep_resolution(pos, quat, prev_pos, q0) < 0.05).all()
    assert collides_along(scene, pos, quat, prev_pos, q0).hit.all()
    # the substep poses alone miss many of these crossings: the test has teeth
    assert (~collides_along(scene, pos, quat, prev_pos, q0, segments=1).hit).sum() >= n // 4


def test_sweep_resolution_hand_values():
    start = torch.tensor([[0.0, 0.0, 0.0]])
    pos, quat, prev_pos, prev_quat = _flight(start, torch.tensor([[SPEED, 0.0, 0.0]]), quat=IDENTITY)
    assert float(sweep_resolution(pos, quat, prev_pos, prev_quat)) == pytest.approx(STEP / 4, rel=1e-5)
    # add a yaw of 0.01 rad per substep: reach = |(0.14345, 0.1619, 0.015 + 0.025)|
    reach = math.sqrt(0.14345**2 + 0.1619**2 + 0.04**2)
    assert BOX.reach == pytest.approx(reach)
    yaw = torch.arange(1, SUBSTEPS + 1, dtype=torch.float32) * 0.01
    quat = torch.stack([torch.tensor(euler_quat(yaw=float(a))) for a in yaw]).unsqueeze(0).float()
    got = float(sweep_resolution(pos, quat, prev_pos, prev_quat, segments=2))
    assert got == pytest.approx((STEP + reach * 0.01) / 2, rel=1e-4)


def test_first_contact_prim_or_ground():
    # descending at 10 m/s from 0.2 m: the box bottom (z - 0.01) reaches the ground at z = 0.01
    obstacle = (Kind.SPHERE, (0.0, 0.0, -5.0), IDENTITY, (0.05, 0.0, 0.0))
    scene = prim_scene([obstacle], n=2, ground_z=0.0)
    start = torch.tensor([[0.0, 0.0, 0.2], [0.0, 0.0, 0.2]])
    pos, quat, prev_pos, prev_quat = _flight(start, torch.tensor([[0.0, 0.0, -10.0]]).expand(2, 3),
                                             quat=IDENTITY, substeps=6)
    scene.pos_w[1, 0] = torch.tensor([0.0, 0.0, 0.0])  # env 1: a ball on the ground, hit first
    hit = collides_along(scene, pos, quat, prev_pos, prev_quat)
    assert hit.hit.all()
    # env 0: z after substep k = 0.2 - 0.04 (k + 1); bottom 0.01 reached in substep 4 (z 0.0 ... 0.04)
    assert hit.prim.tolist() == [GROUND, 0]
    assert int(hit.first_substep[0]) == 4
    assert int(hit.first_substep[1]) == 3  # sphere top 0.05: bottom z - 0.01 <= 0.05 from z = 0.06


def _random_world(n: int, p: int, seed: int) -> Scene:
    """n envs of p random primitives of all kinds in a 6 m cube above a ground at z = 0."""
    g = torch.Generator().manual_seed(seed)
    scene = Scene.empty(n, p)
    scene.kind[:] = torch.randint(0, len(Kind), (n, p), generator=g)
    scene.pos_w[:] = torch.rand(n, p, 3, generator=g) * 6.0 - torch.tensor([3.0, 3.0, 0.0])
    scene.quat_w[:] = torch.nn.functional.normalize(torch.randn(n, p, 4, generator=g), dim=-1)
    scene.size[:] = torch.rand(n, p, 3, generator=g) * 0.8 + 0.02
    scene.size[..., 2] = torch.where(scene.kind == Kind.BOX, scene.size[..., 2], 0.0)
    scene.active[:] = torch.rand(n, p, generator=g) < 0.8
    scene.ground_z[:] = 0.0
    return scene


@pytest.mark.parametrize("seed", [0, 1])
def test_sweep_equals_a_pose_by_pose_check_of_its_samples(seed):
    """The path-level broad phase drops nothing: the sweep's first contact, substep and primitive
    equal collision_info on every interpolated pose in turn (envs far away, near the ground,
    tumbling, and with NaN or zero-quaternion substeps included)."""
    from dronerace.world.collision import _interpolate

    n, segments = 96, 3
    scene = _random_world(n, 30, seed)
    g = torch.Generator().manual_seed(100 + seed)
    start = torch.rand(n, 3, generator=g) * 6.0 - torch.tensor([3.0, 3.0, -0.05])
    start[::7] += torch.tensor([0.0, 0.0, 40.0])  # far above everything
    vel = torch.randn(n, 3, generator=g) * 12.0
    pos, _, prev_pos, _ = _flight(start, vel, substeps=5)
    axis = torch.nn.functional.normalize(torch.randn(n, 3, generator=g), dim=-1)
    rate = torch.rand(n, generator=g) * 20.0
    prev_quat = torch.nn.functional.normalize(torch.randn(n, 4, generator=g), dim=-1)
    t = torch.arange(1, 6, dtype=torch.float32) * DT
    quat = quat_mul(prev_quat.unsqueeze(1).expand(n, 5, 4),
                    quat_from_axis_angle(axis.unsqueeze(1).expand(n, 5, 3), rate.unsqueeze(1) * t))
    pos[5, 2] = float("nan")
    quat[11, 3] = 0.0
    swept = collides_along(scene, pos, quat, prev_pos, prev_quat, segments=segments)
    sample_pos, sample_quat = _interpolate(pos, quat, prev_pos, prev_quat, segments)
    hit = torch.zeros(n, dtype=torch.bool)
    substep = torch.full((n,), -1)
    prim = torch.full((n,), NO_HIT)
    for k in range(sample_pos.shape[1]):
        info = collision_info(scene, sample_pos[:, k], sample_quat[:, k])
        new = info.hit & ~hit
        substep[new] = k // segments
        prim[new] = torch.where(info.prim[new] >= 0, info.prim[new], torch.where(info.ground[new], GROUND, NO_HIT))
        hit |= info.hit
    assert 12 < int(hit.sum()) < n - 12  # both outcomes are exercised
    assert torch.equal(swept.hit, hit)
    assert torch.equal(swept.first_substep, substep)
    assert torch.equal(swept.prim, prim)


def test_far_envs_are_not_sampled(monkeypatch):
    """Only envs whose path comes near a primitive or the ground get their poses interpolated."""
    import dronerace.world.collision as collision

    scene = prim_scene([WALL], 3)
    scene.ground_z[:] = -1.5
    start = torch.tensor([[-0.5, 0.0, 0.0], [-0.5, 30.0, 0.0], [-0.5, 30.0, -1.45]])
    pos, quat, prev_pos, prev_quat = _flight(start, torch.tensor([[SPEED, 0.0, 0.0]] * 3))
    sampled = []
    interpolate = collision._interpolate
    monkeypatch.setattr(collision, "_interpolate", lambda p, *a: sampled.append(p.shape[0]) or interpolate(p, *a))
    swept = collides_along(scene, pos, quat, prev_pos, prev_quat)
    assert sampled == [2]  # env 0 (through the wall) and env 2 (on the ground), not env 1
    assert swept.hit.tolist() == [True, False, True]
    assert swept.prim.tolist() == [0, NO_HIT, GROUND]
