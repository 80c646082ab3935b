"""Waypoint passing: correct side, wrong side, outside the rectangle, at a substep, two in one step."""

import torch

from dronerace.env.gates import advance_targets, path_segments, segment_crossings

IDENTITY = torch.tensor([1.0, 0.0, 0.0, 0.0])


def gates_at(xs: list[float], size: float = 1.0):
    """Waypoints facing +x at (x, 0, 0) for one env."""
    g = len(xs)
    pos = torch.tensor([[[x, 0.0, 0.0] for x in xs]])
    return pos, IDENTITY.expand(1, g, 4), torch.full((1, g), size), torch.full((1, g), size)


def crossed_one(start, end, size=1.0) -> bool:
    out = segment_crossings(torch.tensor([[start]]), torch.tensor([[end]]), *gates_at([0.0], size))
    return bool(out[0, 0, 0])


def test_single_segment_cases():
    assert crossed_one([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0])  # through the centre along +x
    assert not crossed_one([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0])  # wrong direction
    assert not crossed_one([-1.0, 0.6, 0.0], [1.0, 0.6, 0.0])  # outside: |y| = 0.6 > w/2
    assert not crossed_one([-1.0, 0.0, -0.6], [1.0, 0.0, -0.6])  # outside: |z| > h/2
    assert crossed_one([-1.0, 0.45, 0.45], [1.0, 0.45, 0.45])  # inside near a corner
    assert not crossed_one([-2.0, 0.0, 0.0], [-1.0, 0.0, 0.0])  # stops before the plane
    assert not crossed_one([-1.0, 0.0, 0.0], [0.0, 0.0, 0.0])  # t = 1 counts on the next segment
    assert crossed_one([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])  # t = 0
    assert not crossed_one([0.0, 0.0, 0.0], [0.0, 0.3, 0.0])  # parallel to the plane
    assert crossed_one([-1.0, -0.4, 0.0], [1.0, 0.4, 0.0])  # oblique through the opening


def test_rotated_waypoint_normal():
    # a waypoint yawed +90 deg faces +y: crossing along +y passes, a path along +x in front of it does not
    quat = torch.tensor([[[0.70710678, 0.0, 0.0, 0.70710678]]])
    pos, size = torch.zeros(1, 1, 3), torch.ones(1, 1)
    along_y = segment_crossings(torch.tensor([[[0.0, -1.0, 0.0]]]), torch.tensor([[[0.0, 1.0, 0.0]]]),
                                pos, quat, size, size)
    along_x = segment_crossings(torch.tensor([[[-1.0, 0.3, 0.0]]]), torch.tensor([[[1.0, 0.3, 0.0]]]),
                                pos, quat, size, size)
    assert along_y.all() and not along_x.any()


def substep_path(points: list[list[float]]):
    """prev position and the (1, S, 3) substep positions of one env."""
    pts = torch.tensor([points])
    return pts[:, 0], pts[:, 1:]


def test_crossing_between_policy_steps_is_found_at_a_substep():
    # a curved path: the straight line prev -> end stays at y = 2 (outside), but substeps pass the centre
    prev, pos = substep_path([[-1.0, 2.0, 0.0], [-0.5, 1.0, 0.0], [-0.1, 0.1, 0.0], [0.1, 0.1, 0.0],
                              [0.5, 1.0, 0.0], [1.0, 2.0, 0.0]])
    start, end = path_segments(prev, pos)
    crossed = segment_crossings(start, end, *gates_at([0.0, 10.0]))
    assert not segment_crossings(prev.unsqueeze(1), pos[:, -1:], *gates_at([0.0])).any()  # 25 Hz check misses
    target, passed = advance_targets(crossed, torch.tensor([0]), torch.ones(1, 5, dtype=torch.bool), 2)
    assert target.tolist() == [1] and passed.tolist() == [1]
    assert crossed[0, :, 0].tolist() == [False, False, True, False, False]


def test_two_gates_in_one_step_count_in_order():
    xs = torch.linspace(0.0, 2.0, 11)
    prev, pos = torch.zeros(1, 3), torch.stack((xs[1:], torch.zeros(10), torch.zeros(10)), -1).unsqueeze(0)
    start, end = path_segments(prev, pos)
    crossed = segment_crossings(start, end, *gates_at([-5.0, 0.55, 1.55, 9.0]))
    target, passed = advance_targets(crossed, torch.tensor([1]), torch.ones(1, 10, dtype=torch.bool), 3)
    assert target.tolist() == [3] and passed.tolist() == [2]


def test_only_the_target_can_be_passed_and_finished_envs_stop():
    xs = torch.linspace(0.0, 2.0, 11)
    prev = torch.zeros(2, 3)
    pos = torch.stack((xs[1:], torch.zeros(10), torch.zeros(10)), -1).unsqueeze(0).repeat(2, 1, 1)
    start, end = path_segments(prev, pos)
    pos_g, quat, w, h = gates_at([-5.0, 9.0, 1.0])
    crossed = segment_crossings(start, end, pos_g.repeat(2, 1, 1), quat.repeat(2, 1, 1), w.repeat(2, 1),
                                h.repeat(2, 1))
    # env 0 targets waypoint 1 (not on the path): crossing waypoint 2 out of order does not count;
    # env 1 has target = num_tracked = 2, i.e. it has finished: nothing more counts.
    target, passed = advance_targets(crossed, torch.tensor([1, 2]), torch.ones(2, 10, dtype=torch.bool), 2)
    assert target.tolist() == [1, 2] and passed.tolist() == [0, 0]


def test_crossings_after_a_crash_substep_do_not_count():
    xs = torch.linspace(-1.0, 1.0, 11)
    prev = torch.tensor([[-1.2, 0.0, 0.0]])
    pos = torch.stack((xs[1:], torch.zeros(10), torch.zeros(10)), -1).unsqueeze(0)
    start, end = path_segments(prev, pos)
    crossed = segment_crossings(start, end, *gates_at([0.05]))
    valid = torch.arange(10).unsqueeze(0) < 3  # crash at substep 3, crossing on segment 5
    assert advance_targets(crossed, torch.tensor([0]), valid, 1)[1].tolist() == [0]
    assert advance_targets(crossed, torch.tensor([0]), torch.ones(1, 10, dtype=torch.bool), 1)[1].tolist() == [1]
