"""The structured suite's hand-made tracks (issue 34): each loads, its legs are 3-12 m long, its
gates' pass regions are free, a path of the drone's box runs through every gate in order, and each
is what it says (hand-computed checks per kind of gate sequence).

Frames: world (z up); a gate's normal is its x-axis (the pass-through direction).
"""

from __future__ import annotations

import functools
import math

import pytest
import torch
from torch import Tensor
from torch.testing import assert_close

from dronerace.env.gates import segment_crossings
from dronerace.sim.frames import quat_to_rotmat
from dronerace.world.config import DroneBox
from dronerace.world.distance import signed_distance
from dronerace.world.scene import Scene, Tag
from dronerace.world.tracks import TrackSpec, list_tracks
from dronerace.world.tracks import load_track as _load_track

STRUCTURED = ("low_tunnel", "s_bends", "sharp_entry", "slalom", "small_gates", "spiral_climb", "split_s",
              "wall_windows")
LEG_M = (3.0, 12.0)
"""m: allowed distance between consecutive waypoint centres."""
REACH_M = DroneBox().reach
"""m: largest distance of a point of the drone box from the body origin (about 0.22 m): a body
origin farther than this from everything leaves the box clear at any attitude."""
PASS_INSET_M = 0.25
"""m: the pass region is the gate opening shrunk by this on every side (> REACH_M, so the gate's
own frame leaves a body origin there clear)."""
PASS_DEPTH_M = 1.0
"""m: the pass region reaches this far before and behind the gate plane, along the normal."""
APPROACH_M = 0.5
"""m: the reference path reaches each gate along its normal from this far before it, and leaves
it along its normal to this far behind it."""
STEP_M = 0.05
"""m: spacing of the reference path's samples."""
load_track = functools.lru_cache(_load_track)  # each file is read and checked once per session


def _helix(theta_deg: float) -> tuple[float, float, float]:
    """spiral_climb's helix at the angle theta (deg) about the z-axis: radius 5 m, 0.8 m up per
    60 deg, 1.5 m high at -90 deg. Returns (x, y, z) m, world frame."""
    t = math.radians(theta_deg)
    return 5.0 * math.cos(t), 5.0 * math.sin(t), 1.5 + 0.8 * (theta_deg + 90.0) / 60.0


def _half_loop(start: tuple[float, float, float], forward_x: float) -> list[tuple[float, float, float]]:
    """A vertical half loop of radius 2 m down from ``start`` (m, world) that first moves along
    ``forward_x`` (+1 or -1, the world x direction) and ends 4 m below ``start`` moving back."""
    x, y, z = start
    return [(x + forward_x * 2.0 * math.sin(math.radians(a)), y, z - 2.0 + 2.0 * math.cos(math.radians(a)))
            for a in range(15, 181, 15)]


VIAS: dict[str, dict[int, list[tuple[float, float, float]]]] = {
    # round each trunk on the side of the gate before it, 0.75 m from the straight line
    "slalom": {k: [(x, 0.75 * side, 1.5)] for k, x, side in
               ((2, -8.5, 1), (3, -3.5, -1), (4, 1.5, 1), (5, 6.5, -1), (6, 11.5, 1))},
    # past each wall's free end (0.5 m beyond the straight line) with 0.6 m to spare
    "s_bends": {k: [(x, 1.1 * side, 1.65)] for k, x, side in ((2, -9.5, 1), (3, -2.5, -1), (4, 4.5, 1),
                                                              (5, 11.5, -1))},
    "spiral_climb": {k: [_helix(-120.0 + 60.0 * k)] for k in range(1, 10)},  # the helix between gates
    "split_s": {3: _half_loop((0.5, 0.0, 6.0), 1.0), 6: _half_loop((-15.5, 5.0, 6.0), -1.0)},
    # wide of the frame's near end, then round into the gate
    "sharp_entry": {2: [(-6.9, -2.6, 1.7)], 3: [(-2.9, -7.0, 1.6)], 4: [(1.0, -2.2, 1.8)], 6: [(-3.6, 4.6, 1.8)]},
}
"""Points (m, world) the reference path flies through before reaching waypoint k, per track;
the path is waypoint 0, then per gate its vias, its approach point, its centre and its exit point."""


def _scene(spec: TrackSpec, track_only: bool = False) -> Scene:
    scene = spec.to_world(1).scene
    if track_only:
        scene.active &= scene.tag == Tag.TRACK
    return scene


def _normals(spec: TrackSpec) -> Tensor:
    """(G, 3) unit gate normals, world frame."""
    return spec.to_world(1).waypoints.normal_w()[0]


def _path(spec: TrackSpec) -> Tensor:
    """The reference path of ``spec`` sampled every STEP_M. Returns (K, 3) m, world frame."""
    normals = _normals(spec)
    corners = [torch.tensor(spec.waypoints[0].pos)]
    for k in range(1, len(spec.waypoints)):
        centre = torch.tensor(spec.waypoints[k].pos)
        corners += [torch.tensor(v) for v in VIAS.get(spec.name, {}).get(k, [])]
        corners += [centre - APPROACH_M * normals[k], centre, centre + APPROACH_M * normals[k]]
    pieces = []
    for a, b in zip(corners[:-1], corners[1:]):
        n = max(1, math.ceil(float((b - a).norm()) / STEP_M))
        pieces.append(a + torch.linspace(0.0, 1.0, n + 1)[:-1, None] * (b - a))
    return torch.cat(pieces + [corners[-1][None]])


def _pass_region(spec: TrackSpec) -> Tensor:
    """Points of every gate's pass region: a 5 x 5 grid over the opening shrunk by PASS_INSET_M,
    at 9 depths in [-PASS_DEPTH_M, PASS_DEPTH_M] along the normal. Returns (K, 3) m, world frame."""
    rot = quat_to_rotmat(spec.to_world(1).waypoints.quat_w[0])  # (G, 3, 3), columns: the gate axes in world
    out = []
    for k, w in enumerate(spec.waypoints):
        if not w.gate:
            continue
        y, z, x = torch.meshgrid(torch.linspace(-0.5 * w.width + PASS_INSET_M, 0.5 * w.width - PASS_INSET_M, 5),
                                 torch.linspace(-0.5 * w.height + PASS_INSET_M, 0.5 * w.height - PASS_INSET_M, 5),
                                 torch.linspace(-PASS_DEPTH_M, PASS_DEPTH_M, 9), indexing="ij")
        local = torch.stack((x, y, z), -1).reshape(-1, 3)
        out.append(torch.tensor(w.pos) + local @ rot[k].T)
    return torch.cat(out)


def _clearance(scene: Scene, points_w: Tensor, ground: bool = True) -> Tensor:
    """(K,) m: signed distance of each point to the nearest active primitive (and the ground)."""
    return signed_distance(scene, points_w[None], ground=ground)[0]


def _entry_deg(spec: TrackSpec) -> list[float]:
    """Per gate (waypoints 1..G-1): deg between the straight incoming leg and the gate normal."""
    normals = _normals(spec)
    out = []
    for k in range(1, len(spec.waypoints)):
        leg = torch.tensor(spec.waypoints[k].pos) - torch.tensor(spec.waypoints[k - 1].pos)
        out.append(math.degrees(math.acos(float(leg @ normals[k] / leg.norm()))))
    return out


def test_the_structured_tracks_are_shipped_and_tagged():
    tagged = {n for n in list_tracks() if "structured" in load_track(n).suite}
    assert tagged == set(STRUCTURED)
    assert all(load_track(n).suite == ("structured",) for n in STRUCTURED)  # in no training or other suite


@pytest.mark.parametrize("name", STRUCTURED)
def test_legs_lie_within_range_and_gates_inside_the_box(name):
    spec = load_track(name)
    legs = [math.dist(a.pos, b.pos) for a, b in zip(spec.waypoints[:-1], spec.waypoints[1:])]
    assert LEG_M[0] <= min(legs) and max(legs) <= LEG_M[1], legs
    assert not spec.waypoints[0].gate and all(w.gate for w in spec.waypoints[1:])
    assert spec.ground == 0.0 and all(abs(c) <= 20.0 for w in spec.waypoints for c in w.pos[:2])


@pytest.mark.parametrize("name", STRUCTURED)
def test_pass_regions_are_free(name):
    """No obstacle, other gate or the ground within REACH_M of any pass region point."""
    spec = load_track(name)
    points = _pass_region(spec)
    assert len(points) == 25 * 9 * (len(spec.waypoints) - 1)
    assert float(_clearance(_scene(spec), points).min()) > REACH_M


@pytest.mark.parametrize("name", STRUCTURED)
def test_a_path_of_the_drone_box_passes_every_gate_in_order(name):
    spec = load_track(name)
    path = _path(spec)
    clear = _clearance(_scene(spec), path)
    worst = int(clear.argmin())
    assert float(clear[worst]) > REACH_M, f"path point {path[worst].tolist()} is {float(clear[worst]):.3f} m clear"
    lo, hi = spec.bounds or ((-20.0, -20.0, -40.0), (20.0, 20.0, 40.0))
    assert (path > torch.tensor(lo) + REACH_M).all() and (path < torch.tensor(hi) - REACH_M).all()
    wp = spec.to_world(1).waypoints
    crossed = segment_crossings(path[None, :-1], path[None, 1:], wp.pos_w, wp.quat_w, wp.width, wp.height)[0]
    last = -1
    for k in range(1, len(spec.waypoints)):
        later = crossed[last + 1:, k].nonzero()
        assert len(later) > 0, f"the path misses waypoint {k}"
        last += 1 + int(later[0])


def test_slalom_trunks_stand_on_the_straight_lines():
    spec = load_track("slalom")
    gates = [w.pos for w in spec.waypoints[1:]]
    assert [abs(w.pos[1]) for w in spec.waypoints[1:]] == [1.5] * 6
    for (a, b), trunk in zip(zip(gates[:-1], gates[1:]), spec.obstacles, strict=True):
        assert trunk.shape == "cylinder" and 0.15 <= trunk.params["radius"] <= 0.25
        assert trunk.pos[:2] == (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]))  # the leg's midpoint
        assert trunk.pos[2] - 0.5 * trunk.params["length"] == spec.ground  # on the ground


@pytest.mark.parametrize("name", ["slalom", "s_bends"])
def test_the_straight_line_between_gates_is_blocked(name):
    """Flying straight from a gate centre to the next one hits an obstacle on every leg after the first."""
    spec = load_track(name)
    scene = _scene(spec, track_only=True)
    for a, b in zip(spec.waypoints[1:-1], spec.waypoints[2:]):
        line = torch.tensor(a.pos) + torch.linspace(0, 1, 200)[:, None] * (torch.tensor(b.pos) - torch.tensor(a.pos))
        assert float(_clearance(scene, line).min()) < 0


def test_s_bend_walls_reach_half_a_metre_past_the_line():
    """Each wall stands midway along its leg, from the next gate's side to 0.5 m past the line."""
    spec = load_track("s_bends")
    for a, b, wall in zip(spec.waypoints[1:-1], spec.waypoints[2:], spec.obstacles, strict=True):
        _, width, height = wall.params["size"]
        side = math.copysign(1.0, b.pos[1])  # the next gate's side of the x-axis
        assert wall.pos[0] == 0.5 * (a.pos[0] + b.pos[0]) and a.pos[1] + b.pos[1] == 0.0  # the line crosses y = 0
        assert wall.pos[1] - side * 0.5 * width == pytest.approx(-side * 0.5)  # the free end
        assert side * (wall.pos[1] + side * 0.5 * width) >= 4.5 and wall.pos[2] == 0.5 * height == 1.75


def test_wall_windows_have_no_hole_but_the_gate():
    """Over each wall (y in [-6, 6], z in [0, 4.5], at the gate's x) every point is inside an
    obstacle or the gate frame unless it lies in the gate opening."""
    spec = load_track("wall_windows")
    scene = _scene(spec)
    y, z = torch.meshgrid(torch.linspace(-5.95, 5.95, 60), torch.linspace(0.05, 4.45, 23), indexing="ij")
    for w in spec.waypoints[1:]:
        wall = torch.stack((torch.full_like(y, w.pos[0]), y, z), -1).reshape(-1, 3)
        opening = (((wall[:, 1] - w.pos[1]).abs() <= 0.5 * w.width + 1e-3)  # 1 mm: points on the edge
                   & ((wall[:, 2] - w.pos[2]).abs() <= 0.5 * w.height + 1e-3))
        assert (_clearance(scene, wall)[~opening] <= 0).all() and opening.sum() > 0


def test_low_tunnel_gates_are_low_and_roofed():
    spec = load_track("low_tunnel")
    assert all(0.6 <= w.pos[2] - spec.ground <= 1.0 and w.height == 1.0 for w in spec.waypoints[1:])
    roof = _scene(spec, track_only=True)
    for k in (2, 3, 4, 6):  # in the tunnel, and under the bridge
        above = torch.tensor(spec.waypoints[k].pos) + torch.linspace(0, 2, 201)[:, None] * torch.tensor([0.0, 0, 1])
        underside = 0.01 * int((_clearance(roof, above, ground=False) <= 0).float().argmax())
        assert 0.8 <= underside <= 1.15, (k, underside)  # m above the gate centre (1.1 m at gate 4)


def test_spiral_gates_lie_on_the_helix_facing_along_it():
    """Waypoint k at the angle -90 + 60 k deg on the helix, its normal the helix tangent climbing 9 deg."""
    spec = load_track("spiral_climb")
    climb = math.radians(9.0)
    for k, (w, normal) in enumerate(zip(spec.waypoints, _normals(spec), strict=True)):
        theta = math.radians(-90.0 + 60.0 * k)
        assert_close(torch.tensor(w.pos), torch.tensor(_helix(math.degrees(theta))), atol=1e-3, rtol=0)
        tangent = torch.tensor([-math.sin(theta) * math.cos(climb), math.cos(theta) * math.cos(climb), math.sin(climb)])
        assert_close(normal, tangent, atol=1e-6, rtol=0)
    assert spec.waypoints[-1].pos[2] - spec.waypoints[0].pos[2] == pytest.approx(7.2)


def test_split_s_second_gates_lie_below_behind_and_face_back():
    spec = load_track("split_s")
    normals = _normals(spec)
    for high, low in ((2, 3), (5, 6)):
        d = torch.tensor(spec.waypoints[low].pos) - torch.tensor(spec.waypoints[high].pos)
        assert float(d[2]) == -4.0 and float(d @ normals[high]) == pytest.approx(-2.0)
        assert float(normals[low] @ normals[high]) == pytest.approx(-1.0)


def test_small_gates_are_small_and_face_the_bisector():
    """Seen from above, each gate but the last turns the course 25-70 deg and faces the bisector
    of its two legs (within 1 deg, the yaws being whole degrees); the last faces along its leg."""
    spec = load_track("small_gates")
    assert all(w.width == w.height == 1.0 for w in spec.waypoints)
    xy = [w.pos[:2] for w in spec.waypoints]
    heading = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(xy[:-1], xy[1:])]  # rad, per leg
    for k in range(1, len(xy)):
        h_in, h_out = heading[k - 1], heading[min(k, len(heading) - 1)]
        turn = abs(math.degrees(math.remainder(h_out - h_in, math.tau)))
        assert k == len(xy) - 1 or 25 <= turn <= 70, (k, turn)
        bisector = math.degrees(math.atan2(math.sin(h_in) + math.sin(h_out), math.cos(h_in) + math.cos(h_out)))
        assert abs(math.remainder(spec.waypoints[k].rpy_deg[2] - bisector, 360.0)) < 1.0, k


def test_sharp_entries_lie_between_60_and_120_degrees():
    """Each gate faces 60-120 deg away from its incoming leg and (seen from above, to the rounding
    of its 0.01 m coordinates) along its outgoing one."""
    spec = load_track("sharp_entry")
    entry = _entry_deg(spec)
    assert all(59.5 <= e <= 120.5 for e in entry) and max(entry) >= 119.5, entry
    for w, nxt in zip(spec.waypoints[1:-1], spec.waypoints[2:]):
        heading = math.degrees(math.atan2(nxt.pos[1] - w.pos[1], nxt.pos[0] - w.pos[0]))
        assert abs(math.remainder(heading - w.rpy_deg[2], 360.0)) < 0.5
