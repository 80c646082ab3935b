"""The pruned clearance query equals the full exact one; a straight line past a box."""

import math

import pytest
import torch

from dronerace.evaluate.clearance import body_clearance, step_centre_clearance
from dronerace.evaluate.recording import episode_index
from dronerace.world.config import DroneBox
from dronerace.world.distance import drone_clearance, signed_distance
from dronerace.world.scene import Kind, Scene, Tag


def _random_scene(n: int, p: int, g: torch.Generator) -> Scene:
    s = Scene.empty(n, p)
    s.kind = torch.randint(0, 4, (n, p), generator=g)
    s.pos_w = torch.rand(n, p, 3, generator=g) * 12 - 6
    q = torch.randn(n, p, 4, generator=g)
    s.quat_w = q / q.norm(dim=-1, keepdim=True)
    s.size = torch.rand(n, p, 3, generator=g) * 1.5 + 0.05
    s.size[:, :3] = torch.tensor([0.1, 6.0, 2.0])  # a few long walls loosen the lower bounds
    s.active = torch.rand(n, p, generator=g) < 0.9
    s.tag = torch.full((n, p), int(Tag.TRACK))
    s.ground_z = torch.where(torch.rand(n, generator=g) < 0.5, -3.0, -math.inf)
    return s


def _random_path(n: int, t: int, s: int, g: torch.Generator,
                 speed: float = 1.0) -> tuple[torch.Tensor, torch.Tensor]:
    start = torch.rand(n, 1, 1, 3, generator=g) * 10 - 5
    vel = torch.randn(n, 1, 1, 3, generator=g) * speed
    time = torch.arange(t * s, dtype=torch.float32).view(1, t, s, 1) * 0.04
    quat = torch.randn(n, t, s, 4, generator=g)
    return start + vel * time, quat / quat.norm(dim=-1, keepdim=True)


@pytest.mark.parametrize("speed", [1.0, 60.0])  # m/s: the prune bounds a step's path by its box
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pruned_centre_equals_full(seed: int, speed: float) -> None:
    g = torch.Generator().manual_seed(seed)
    scene = _random_scene(6, 40, g)
    pos, _ = _random_path(6, 1, 5, g, speed)
    got = step_centre_clearance(scene, pos[:, 0], nearest=3)
    assert torch.equal(got, signed_distance(scene, pos[:, 0], ground=True).amin(1))  # exact, not close


@pytest.mark.parametrize("seed", [0, 1])
def test_body_clearance_gives_exact_episode_minimum(seed: int) -> None:
    g = torch.Generator().manual_seed(seed)
    n, t, s = 3, 6, 4
    scene = _random_scene(n, 30, g)
    pos, quat = _random_path(n, t, s, g)
    done = torch.zeros(n, t, dtype=torch.bool)
    done[:, 2] = done[:, 5] = True
    ids, active = episode_index(done, 2)
    centre = torch.stack([step_centre_clearance(scene, pos[:, k]) for k in range(t)], 1)
    body = body_clearance(scene, pos, quat, centre, ids, active, DroneBox())
    per_pose = scene.select(torch.arange(n).repeat_interleave(t * s))
    brute = drone_clearance(per_pose, pos.reshape(-1, 3), quat.reshape(-1, 4), ground=True).view(n, t, s).amin(2)
    for e in range(2 * n):
        sel = ids == e
        assert float(body[sel].min()) == pytest.approx(float(brute[sel].min()), abs=1e-6)
    assert (body >= brute - 1e-6).all()  # a skipped step is +inf, never below the truth


def test_straight_line_past_a_box() -> None:
    # unit cube (half extents 0.5) at the origin; the drone flies along x at y = 2, z = 0, level
    scene = Scene.empty(1, 10)
    scene.active[0, 0] = True
    scene.kind[0, 0] = Kind.BOX
    scene.size[0, 0] = torch.tensor([0.5, 0.5, 0.5])
    x = torch.linspace(-3, 3, 7)
    pos = torch.stack([x, torch.full_like(x, 2.0), torch.zeros_like(x)], -1).view(1, 1, 7, 3)
    quat = torch.tensor([1.0, 0, 0, 0]).expand(1, 1, 7, 4)
    centre = step_centre_clearance(scene, pos[:, 0], nearest=2).view(1, 1)
    ids, active = episode_index(torch.ones(1, 1, dtype=torch.bool), 1)
    body = body_clearance(scene, pos, quat, centre, ids, active, DroneBox())
    # closest approach at x = 0: centre 2 - 0.5 = 1.5 m; the box reaches 0.3238 / 2 m sideways
    assert float(centre) == pytest.approx(1.5, abs=1e-5)
    assert float(body) == pytest.approx(1.5 - 0.3238 / 2, abs=1e-5)


def test_nothing_to_measure_is_inf() -> None:
    scene = Scene.empty(2, 3)
    centre = step_centre_clearance(scene, torch.zeros(2, 4, 3))
    assert torch.isinf(centre).all()
