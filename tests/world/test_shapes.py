"""Composite shapes: hand-computed bar layouts and the tree statistics."""

from __future__ import annotations

import math

import torch
from torch.testing import assert_close

from dronerace.sim.frames import quat_rotate, rot_z
from dronerace.world import shapes
from dronerace.world.config import TreeCfg
from dronerace.world.scene import Kind


def _axis(prims: shapes.Prims) -> torch.Tensor:
    """Local z-axis of every primitive in its parent frame."""
    return quat_rotate(prims.quat, torch.tensor([0.0, 0.0, 1.0]).expand(prims.pos.shape))


def test_gate_bars_layout():
    bars = shapes.gate_bars(torch.tensor([1.5]), torch.tensor([1.8]), depth=0.15, bar_width=0.225, bar_length=2.0)
    assert bars.kind.tolist() == [[Kind.BOX] * 4]
    # top / bottom at z = ±(1.8 + 0.225) / 2, left / right at y = ±(1.5 + 0.225) / 2
    assert_close(bars.pos[0], torch.tensor([[0, 0, 1.0125], [0, 0, -1.0125], [0, 0.8625, 0], [0, -0.8625, 0]]))
    assert_close(bars.size[0], torch.tensor([[0.075, 1.0, 0.1125]]).expand(4, 3))
    # the side bars are turned 90 deg about x: their long (local y) axis is vertical
    long_axis = quat_rotate(bars.quat[0], torch.tensor([0.0, 1.0, 0.0]).expand(4, 3))
    assert_close(long_axis[2:].abs(), torch.tensor([[0.0, 0, 1], [0, 0, 1]]), atol=1e-6, rtol=0)


def test_hollow_cuboid_gate_frame():
    frame = shapes.hollow_cuboid(torch.tensor([0.15]), torch.tensor([[1.0, 2.0]]), torch.tensor([[1.3, 2.3]]))
    assert_close(frame.pos[0], torch.tensor([[0, 0, 1.075], [0, 0, -1.075], [0, 0.575, 0], [0, -0.575, 0]]))
    assert_close(frame.size[0], torch.tensor([[0.075, 0.65, 0.075], [0.075, 0.65, 0.075],
                                              [0.075, 0.075, 1.0], [0.075, 0.075, 1.0]]))


def test_wireframe_edges_inside_outer_extent():
    w = shapes.wireframe(torch.tensor([[1.0, 2.0, 3.0]]), torch.tensor([0.2]))
    assert w.kind.shape == (1, 12)
    extent = (w.pos.abs() + w.size).amax(1)[0]
    assert_close(extent, torch.tensor([0.5, 1.0, 1.5]))
    # the four bars along x sit at y = ±0.9, z = ±1.4 and span the full 1 m
    assert_close(w.pos[0, :4, 1:].abs(), torch.tensor([[0.9, 1.4]]).expand(4, 2))
    assert_close(w.size[0, :4], torch.tensor([[0.5, 0.1, 0.1]]).expand(4, 3))


def test_single_primitives_use_scene_conventions():
    assert_close(shapes.box(torch.tensor([[1.0, 2.0, 4.0]])).size, torch.tensor([[[0.5, 1.0, 2.0]]]))
    assert_close(shapes.capsule(torch.tensor([0.3]), torch.tensor([1.0])).size, torch.tensor([[[0.3, 0.5, 0.0]]]))
    assert shapes.cylinder(torch.tensor([0.3]), torch.tensor([1.0])).kind.item() == Kind.CYLINDER
    assert_close(shapes.sphere(torch.tensor([0.7])).size, torch.tensor([[[0.7, 0.0, 0.0]]]))


def test_transform_moves_and_rotates():
    b = shapes.hollow_cuboid(torch.tensor([0.15]), torch.tensor([[1.0, 2.0]]), torch.tensor([[1.3, 2.3]]))
    moved = b.transform(torch.tensor([[10.0, 0.0, 0.0]]), rot_z(torch.tensor([math.pi / 2])))
    # the right slab at local y = -0.575 goes to world x = 10 + 0.575
    assert_close(moved.pos[0, 3], torch.tensor([10.575, 0.0, 0.0]), atol=1e-6, rtol=0)


def test_tree_statistics():
    cfg = TreeCfg()
    t = shapes.tree(cfg, (200,), torch.Generator().manual_seed(0), "cpu")
    assert t.kind.shape == (200, 13) and (t.kind == Kind.CAPSULE).all()
    radius, length = t.size[..., 0], 2 * t.size[..., 1]
    for sl, (r_rng, l_rng) in ((slice(0, 1), (cfg.trunk_radius, cfg.trunk_length)),
                               (slice(1, 5), (cfg.primary_radius, cfg.primary_length)),
                               (slice(5, 13), (cfg.secondary_radius, cfg.secondary_length))):
        assert (radius[:, sl] >= r_rng[0]).all() and (radius[:, sl] <= r_rng[1]).all()
        assert (length[:, sl] >= l_rng[0] - 1e-5).all() and (length[:, sl] <= l_rng[1] + 1e-5).all()
    axis = _axis(t)
    trunk_base = t.pos[:, 0] - axis[:, 0] * t.size[:, 0, 1:2]
    assert_close(trunk_base, torch.zeros(200, 3), atol=1e-5, rtol=0)
    lean = torch.rad2deg(torch.acos(axis[:, 0, 2]))
    assert (lean >= 17.0 - 1e-3).all() and (lean <= 32.0 + 1e-3).all()
    # every primary starts on the trunk segment: its base is collinear with the trunk axis
    p_base = t.pos[:, 1:5] - axis[:, 1:5] * t.size[:, 1:5, 1:2]
    along = (p_base * axis[:, :1]).sum(-1, keepdim=True)
    assert_close(p_base, along * axis[:, :1], atol=1e-4, rtol=0)
    # whole-tree size close to the Aerial Gym set: mean height 8.9 m, mean footprint 5.8 x 5.9 m
    ends = torch.cat((t.pos + axis * t.size[..., 1:2], t.pos - axis * t.size[..., 1:2]), 1)
    assert 8.0 < ends[..., 2].amax(1).mean() < 10.5
    footprint = ends[..., :2].amax(1) - ends[..., :2].amin(1)
    assert ((footprint.mean(0) > 5.0) & (footprint.mean(0) < 7.0)).all()
