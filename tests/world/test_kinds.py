"""Structured segment kinds: off by default (no draws), shares, config errors, each kind's geometry within
its ranges (property tests), flyable worlds (every pass region and straight approach free, the line
obstacles leaving a side gap), the low kind's ground and walls, and the density scale."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from hypothesis import Phase, given, settings
from hypothesis import strategies as st
from torch.testing import assert_close

from dronerace.cfg import update
from dronerace.errors import ConfigError
from dronerace.sim.frames import quat_conj, quat_rotate, quat_to_rotmat
from dronerace.world.collision import drone_box_collides, out_of_bounds
from dronerace.world.config import DroneBox, ObstacleCfg, WaypointGenCfg, WorldCfg
from dronerace.world.gate_box import gate_half_extents, keep_free_boxes
from dronerace.world.generator import clearance_radius, generate_waypoints
from dronerace.world.kind_config import KindShareCfg, SegmentKind, SegmentKindsCfg, ZigzagCfg
from dronerace.world.kinds import relative_params
from dronerace.world.levels import random_world
from dronerace.world.obstacles import _groups, num_prims, place_obstacles
from dronerace.world.scene import Scene
from dronerace.world.tracks import load_track

NAMES = tuple(k.name.lower() for k in SegmentKind if k != SegmentKind.PAPER)
BAR = ObstacleCfg().gate_bar_width
BOX = DroneBox()
PROPERTY = settings(max_examples=4, deadline=None, derandomize=True, phases=(Phase.explicit, Phase.generate))
"""Hypothesis on fixed seeds (derandomized): the same examples every run."""


def _world_cfg(g: int, shares: dict[str, float], kinds: dict | None = None, size: float | None = None,
               **world) -> WorldCfg:
    """Bare obstacles (gate bars and the kinds' own), bars on every gate, 1.0-2.0 m gates (or ``size``);
    ``kinds``: more fields of the kinds; ``world``: more WorldCfg fields."""
    fields = {name: {"share": share} for name, share in shares.items()}
    for name, more in (kinds or {}).items():
        fields[name] = {**fields.get(name, {}), **more}
    data = {"generator": {"num_waypoints": g, "gate_flag": 1, "kinds": fields,
                          "size_range": [size, size] if size else [1.0, 2.0]},
            "obstacles": {"num_trees": 0, "num_walls": 0}, **world}
    return update(WorldCfg(), data, "test")


def _draw(cfg: WaypointGenCfg, n: int, seed: int):
    return generate_waypoints(cfg, n, torch.Generator().manual_seed(seed), "cpu", gate_bar_width=BAR)


def _only(name: str, g: int = 6, **fields) -> WaypointGenCfg:
    return update(WaypointGenCfg(num_waypoints=g), {"kinds": {name: {"share": 1.0, **fields}}}, "test")


def _legs(pos: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Unit leg directions (N, G-1, 3), their headings and climbs (N, G-1) rad."""
    d = pos[:, 1:] - pos[:, :-1]
    d = d / d.norm(dim=-1, keepdim=True)
    return d, torch.atan2(d[..., 1], d[..., 0]), torch.asin(d[..., 2])


def _axes(quat: torch.Tensor) -> torch.Tensor:
    return quat_to_rotmat(quat)  # columns: normal, width axis, height axis


def _wrap(a: torch.Tensor) -> torch.Tensor:
    return torch.atan2(a.sin(), a.cos())


def _angle(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    return torch.atan2(torch.cross(a, b, dim=-1).norm(dim=-1), (a * b).sum(-1))


def _inside(x: torch.Tensor, rng: tuple[float, float], tol: float = 1e-4) -> bool:
    return bool(((x >= rng[0] - tol) & (x <= rng[1] + tol)).all())


def _leg_bounds(wp, p, cfg: WaypointGenCfg, rng: tuple[float, float]) -> tuple[torch.Tensor, torch.Tensor]:
    rho = clearance_radius(wp.width, wp.height, wp.gate, BAR)
    lo = torch.clamp_min(rho[:, :-1] + rho[:, 1:] + cfg.kinds.approach, rng[0])
    return lo, lo.clamp_min(rng[1])


# --- off by default, shares, errors ------------------------------------------------------------------


def test_kinds_off_draw_nothing_and_add_no_slots():
    # zero shares (the default) leave every draw as it was, whatever the kinds' ranges
    quiet = SegmentKindsCfg(zigzag=ZigzagCfg(r_range=(1.0, 2.0)), cages=KindShareCfg())
    g_a, g_b = torch.Generator().manual_seed(3), torch.Generator().manual_seed(3)
    a, pa = generate_waypoints(WaypointGenCfg(), 64, g_a, "cpu", gate_bar_width=BAR)
    b, pb = generate_waypoints(WaypointGenCfg(kinds=quiet), 64, g_b, "cpu", gate_bar_width=BAR)
    assert torch.equal(a.pos_w, b.pos_w) and torch.equal(a.quat_w, b.quat_w) and torch.equal(g_a.get_state(),
                                                                                         g_b.get_state())
    assert (pa["kind"] == SegmentKind.PAPER).all() and not pa["vertical"].any()
    cfg = ObstacleCfg()
    assert num_prims(cfg, 4, SegmentKindsCfg()) == num_prims(cfg, 4)
    s_a = place_obstacles(cfg, a, pa, torch.Generator().manual_seed(1))[0]
    s_b = place_obstacles(cfg, a, pa, torch.Generator().manual_seed(1), SegmentKindsCfg())[0]
    assert torch.equal(s_a.pos_w, s_b.pos_w) and torch.equal(s_a.active, s_b.active)


def test_kinds_are_drawn_by_their_shares():
    assert [f.name for f in dataclasses.fields(SegmentKindsCfg) if f.name not in ("approach", "share_scale")] == list(NAMES)
    shares = dict(zip(NAMES, (0.05, 0.1, 0.0, 0.15, 0.05, 0.1, 0.05, 0.1, 0.1)))
    cfg = _world_cfg(4, shares).generator
    n = 2000
    kind = _draw(cfg, n, 0)[1]["kind"]
    freq = torch.bincount(kind, minlength=len(SegmentKind)).double() / n
    want = torch.tensor([0.3, *shares.values()], dtype=torch.float64)
    assert (freq - want).abs().max() < 4 * math.sqrt(0.25 / n)  # 4 standard errors at most
    assert freq[SegmentKind.SMALL_GATES] == 0.0  # a zero share is never drawn


def test_share_scale_multiplies_every_share():
    halved = dict(zip(NAMES, (0.04, 0.035, 0.025, 0.025, 0.025, 0.04, 0.02, 0.02, 0.02)))
    doubled = _world_cfg(4, {k: 2 * v for k, v in halved.items()}).generator
    scaled = dataclasses.replace(doubled, kinds=dataclasses.replace(doubled.kinds, share_scale=0.5))
    assert scaled.kinds.shares() == tuple(halved.values())  # halving is exact in binary
    assert torch.equal(_draw(scaled, 256, 3)[1]["kind"], _draw(_world_cfg(4, halved).generator, 256, 3)[1]["kind"])


def test_the_world_keeps_each_envs_kind():
    cfg = _world_cfg(4, {"zigzag": 0.3, "small_gates": 0.3, "walls": 0.2})
    world = random_world(cfg, 8, torch.Generator().manual_seed(2), "cpu")
    drawn = _draw(cfg.generator, 8, 2)[1]["kind"]  # the world's first draws are the generator's
    assert world.kind.dtype == torch.long and torch.equal(world.kind, drawn) and len(set(drawn.tolist())) >= 3
    fresh = random_world(cfg, 2, torch.Generator().manual_seed(5), "cpu")
    rest, before = torch.tensor([0, 2, 4, 5, 6, 7]), world.kind.clone()
    world.assign(torch.tensor([1, 3]), fresh)
    assert torch.equal(world.kind[[1, 3]], fresh.kind) and torch.equal(world.kind[rest], before[rest])
    assert torch.equal(world.select(torch.tensor([3, 0])).kind, world.kind[[3, 0]])
    assert torch.equal(world.mirrored().kind, world.kind)
    # kinds off, and a track file: every env the paper's
    assert (random_world(_world_cfg(4, {}), 8, torch.Generator().manual_seed(2), "cpu").kind == SegmentKind.PAPER).all()
    assert (load_track("kebab").to_world(3).kind == SegmentKind.PAPER).all()


@pytest.mark.parametrize("data, message", [
    ({"zigzag": {"share": 0.7}, "walls": {"share": 0.4}},
     r"x\.yaml: generator\.kinds: the kinds' shares sum to 1\.1, above 1 \(the paper's segments take 1 minus"),
    ({"zigzag": {"r_range": [6.0, 3.0]}}, r"x\.yaml: generator\.kinds\.zigzag\.r_range: lower bound 6 exceeds upper"),
    ({"wide_entry": {"angle_range": [0.0, 4.0]}},
     r"generator\.kinds\.wide_entry\.angle_range\[1\]: 4\.0 is out of range \[0, 3\.14159\]"),
    ({"zigzag": {"share": 0.3}, "walls": {"share": 0.3}, "share_scale": 2.0},
     r"generator\.kinds: the kinds' shares times share_scale 2 sum to 1\.2, above 1"),
    ({"share_scale": 0.0}, r"generator\.kinds\.share_scale: 0\.0 is out of range \[0\.001, 1000\]"),
    ({"cages": {"share": 1.5}}, r"generator\.kinds\.cages\.share: 1\.5 is out of range \[0, 1\]"),
    ({"frames": {"colour": 1}}, r"generator\.kinds\.frames\.colour: unknown field"),
])
def test_bad_kinds_are_rejected(data, message):
    with pytest.raises(ConfigError, match=message):
        update(WorldCfg(), {"generator": {"kinds": data}}, "x.yaml")


def test_kinds_need_three_waypoints():
    with pytest.raises(ConfigError, match=r"WaypointGenCfg: kinds: the structured kinds need at least 3 waypoints, "
                                          r"num_waypoints is 2"):
        WaypointGenCfg(num_waypoints=2, anchor_id=0, kinds=SegmentKindsCfg(zigzag=ZigzagCfg(share=0.5)))


# --- geometry of each kind ---------------------------------------------------------------------------


def test_relative_params_measure_the_paper_chain():
    cfg = WaypointGenCfg(num_waypoints=6, gamma_range=(0.1, 0.3))  # gamma > 0: alpha is defined
    wp, p = _draw(cfg, 64, 0)
    got = relative_params(wp.pos_w, wp.quat_w)
    for name in ("psi", "theta", "gamma", "r"):
        assert_close(got[name], p[name], atol=2e-3, rtol=1e-4)
    assert_close(_wrap(got["alpha"] - p["alpha"]), torch.zeros_like(p["alpha"]), atol=2e-2, rtol=0)


def _upright(quat: torch.Tensor) -> None:
    assert_close(_axes(quat)[..., 2, 1], torch.zeros(quat.shape[:-1]), atol=1e-5, rtol=0)  # width axis level


def _segment_frames_point_along_the_legs(wp, p) -> None:
    """The obstacle manager's segment frames Q_k Rz(ψ) Ry(-θ) x̂ point from waypoint k to k+1."""
    d, _, _ = _legs(wp.pos_w)
    psi, theta = p["psi"], p["theta"]
    local = torch.stack((theta.cos() * psi.cos(), theta.cos() * psi.sin(), theta.sin()), -1)
    assert_close(quat_rotate(wp.quat_w[:, :-1], local), d, atol=1e-4, rtol=0)
    assert_close((wp.pos_w[:, 1:] - wp.pos_w[:, :-1]).norm(dim=-1), p["r"], atol=1e-4, rtol=1e-5)


@PROPERTY
@given(seed=st.integers(0, 2**31 - 1), g=st.integers(3, 7))
def test_zigzag_geometry(seed, g):
    cfg = _only("zigzag", g)
    z = cfg.kinds.zigzag
    wp, p = _draw(cfg, 64, seed)
    d, heading, climb = _legs(wp.pos_w)
    lo, hi = _leg_bounds(wp, p, cfg, z.r_range)
    assert (p["r"] >= lo - 1e-4).all() and (p["r"] <= hi + 1e-4).all()
    assert _inside(climb, z.climb_range)
    turn = _wrap(heading[:, 1:] - heading[:, :-1])
    assert _inside(turn.abs(), z.turn_range)
    assert (turn[:, 1:] * turn[:, :-1] < 0).all()  # alternating
    bisector = torch.cat((d[:, :1], torch.nn.functional.normalize(d[:, :-1] + d[:, 1:], dim=-1), d[:, -1:]), 1)
    assert_close(_axes(wp.quat_w)[..., 0], bisector, atol=1e-4, rtol=0)
    _upright(wp.quat_w)
    _segment_frames_point_along_the_legs(wp, p)
    assert (p["kind"] == SegmentKind.ZIGZAG).all()


@PROPERTY
@given(seed=st.integers(0, 2**31 - 1), g=st.integers(3, 7))
def test_wide_entry_geometry(seed, g):
    cfg = _only("wide_entry", g)
    e = cfg.kinds.wide_entry
    wp, p = _draw(cfg, 64, seed)
    d, heading, climb = _legs(wp.pos_w)
    normal = _axes(wp.quat_w)[..., 0]
    assert _inside(_angle(d, normal[:, 1:]), e.angle_range)  # entry: incoming leg to the gate normal
    assert _angle(d, normal[:, 1:]).max() > 1.8  # beyond 100°: arriving from the exit side
    normal_heading = torch.atan2(normal[:, :-1, 1], normal[:, :-1, 0])
    assert _inside(_wrap(heading - normal_heading), e.exit_range)
    assert _inside(climb, e.climb_range)
    assert_close(normal[:, 0, 2], torch.zeros(64), atol=1e-6, rtol=0)  # waypoint 0 level
    lo, hi = _leg_bounds(wp, p, cfg, e.r_range)
    assert (p["r"] >= lo - 1e-4).all() and (p["r"] <= hi + 1e-4).all()
    _upright(wp.quat_w)
    _segment_frames_point_along_the_legs(wp, p)
    assert_close(p["gamma"], _angle(d, normal[:, 1:]), atol=1e-4, rtol=0)  # gamma measures the entry


@PROPERTY
@given(seed=st.integers(0, 2**31 - 1), g=st.integers(3, 7))
def test_vertical_geometry(seed, g):
    cfg = _only("vertical", g)
    v_cfg = cfg.kinds.vertical
    n = 128
    wp, p = _draw(cfg, n, seed)
    d, _, climb = _legs(wp.pos_w)
    normal = _axes(wp.quat_w)[..., 0]
    vertical = p["vertical"]
    assert (vertical.sum(-1) == 1).all()
    v = vertical.float().argmax(-1)
    first = 1 if g == 3 else 2
    assert (v >= first).all() and (v <= g - 2).all() and len(v.unique()) == g - 1 - first
    up = normal[vertical][:, 2]
    assert_close(up.abs(), torch.ones(n), atol=1e-6, rtol=0)
    legs = torch.arange(g - 1)
    steep = (legs == (v - 1).unsqueeze(-1)) | (legs == v.unsqueeze(-1))
    assert _inside(climb[steep].abs(), v_cfg.steep_range)
    assert (climb[steep].sign() == up.repeat_interleave(2).sign()).all()  # both legs climb, or both dive
    assert _inside(climb[~steep], v_cfg.climb_range)
    bisector = torch.cat((d[:, :1], torch.nn.functional.normalize(d[:, :-1] + d[:, 1:], dim=-1), d[:, -1:]), 1)
    assert_close(normal[~vertical], bisector[~vertical], atol=1e-4, rtol=0)
    lo, hi = _leg_bounds(wp, p, cfg, v_cfg.r_range)
    assert (p["r"] >= lo - 1e-4).all() and (p["r"] <= hi + 1e-4).all()
    _upright(wp.quat_w)
    _segment_frames_point_along_the_legs(wp, p)


def test_chains_that_fold_back_keep_the_paper_chain():
    # turned by 3.1 rad at every gate, each leg runs back along the one before: waypoint k+2 lands next to k
    cfg = _only("wide_entry", 5, angle_range=(3.1, 3.1), exit_range=(0.0, 0.0), r_range=(5.0, 5.0))
    wp, p = _draw(cfg, 32, 0)
    assert (p["kind"] == SegmentKind.PAPER).all()
    assert _inside(p["r"], (6.0, 18.0))  # the paper's chains
    # the default ranges fold rarely: every kept chain keeps its waypoints apart
    shares = dict.fromkeys(("zigzag", "wide_entry", "vertical"), 1 / 3)
    cfg = _world_cfg(6, shares).generator
    wp, p = _draw(cfg, 1000, 0)
    assert (p["kind"] != SegmentKind.PAPER).float().mean() > 0.99
    rho = clearance_radius(wp.width, wp.height, wp.gate, BAR)
    dist = (wp.pos_w.unsqueeze(1) - wp.pos_w.unsqueeze(2)).norm(dim=-1)
    i = torch.arange(6)
    far = (i.unsqueeze(0) - i.unsqueeze(1)).abs() >= 2
    assert (dist >= rho.unsqueeze(1) + rho.unsqueeze(2) + cfg.kinds.approach)[:, far].all()


def test_small_gates_and_the_modifier_kinds_keep_the_paper_poses():
    shares = {"small_gates": 0.5, "line_poles": 0.5}
    cfg = _world_cfg(4, shares).generator
    wp, p = _draw(cfg, 256, 0)
    small = p["kind"] == SegmentKind.SMALL_GATES
    assert 0.3 < small.float().mean() < 0.7
    assert (wp.width[small] == 1.0).all() and (wp.height[small] == 1.0).all()
    assert _inside(wp.width[~small], (1.0, 2.0)) and _inside(wp.height[~small], (1.0, 2.0))
    # the paper's chain: r, psi, theta within the paper's ranges
    assert _inside(p["r"], (6.0, 18.0)) and _inside(p["psi"], (-0.3, 0.3)) and _inside(p["theta"], (-0.3, 0.3))


# --- flyable worlds ----------------------------------------------------------------------------------


def _slots(cfg: WorldCfg) -> dict[str, slice]:
    """Slot ranges of the optional groups of a bare config's scenes (after the gate bars)."""
    g = cfg.generator.num_waypoints
    start, per = num_prims(cfg.obstacles, g), {"blockers": 1, "cages": 12, "poles": 1, "line_poles": 1, "frames": 4}
    out = {}
    for name, on in _groups(cfg.obstacles, cfg.generator.kinds).items():
        if on:
            out[name] = slice(start, start + (g - 2) * per[name])
            start = out[name].stop
    assert start == num_prims(cfg.obstacles, g, cfg.generator.kinds)
    return out


def _without(scene: Scene, slots: list[slice]) -> Scene:
    active = scene.active.clone()
    for s in slots:
        active[:, s] = False
    return dataclasses.replace(scene, active=active)


def _blocked(world, scene: Scene, k: int, local: torch.Tensor) -> torch.Tensor:
    """(N,) whether the drone box facing gate k's normal at ``local`` (N, 3) in its frame collides or is out."""
    q = world.waypoints.quat_w[:, k]
    p = world.waypoints.pos_w[:, k] + quat_rotate(q, local)
    return drone_box_collides(scene, p, q, BOX) | out_of_bounds(p, world.bounds_lo_w, world.bounds_hi_w)


@settings(max_examples=3, deadline=None, derandomize=True, phases=(Phase.explicit, Phase.generate))
@given(seed=st.integers(0, 2**31 - 1), g=st.sampled_from([4, 6]))
def test_every_kind_leaves_each_pass_region_and_straight_approach_free(seed, g):
    """All kinds in equal shares: in front of every flown gate the drone box fits along the gate's axis
    over the approach (every obstacle but the line obstacles, poles and blockers, which may stand in it),
    and in the gate plane at the centre and the four corners of the opening shrunk by its reach (every
    obstacle, the line obstacles included: nothing overlaps a pass region); inside the walls."""
    cfg = _world_cfg(g, dict.fromkeys(NAMES, 1 / len(NAMES)), bounds_lo=[-120, -120, -60], bounds_hi=[120, 120, 100])
    n = 180
    world = random_world(cfg, n, torch.Generator().manual_seed(seed), "cpu")
    slots = _slots(cfg)
    assert world.scene.num_prims == num_prims(cfg.obstacles, g, cfg.generator.kinds)
    solid = _without(world.scene, [slots["blockers"], slots["line_poles"]])
    wp, reach, zero = world.waypoints, BOX.reach, torch.zeros(n)
    for k in range(1, g - 1):
        for x in torch.linspace(-cfg.generator.kinds.approach, 0.0, 5):
            assert not _blocked(world, solid, k, torch.stack((x.expand(n), zero, zero), -1)).any(), (k, float(x))
        for sy in (-1.0, 1.0):
            for sz in (-1.0, 1.0):
                corner = torch.stack((zero, sy * (wp.width[:, k] / 2 - reach), sz * (wp.height[:, k] / 2 - reach)), -1)
                assert not _blocked(world, world.scene, k, corner).any(), (k, sy, sz)
    active = world.scene.active
    for name in ("line_poles", "frames", "cages", "walls"):  # every obstacle kind actually placed some
        group = slots["blockers" if name == "walls" else name]
        assert active[:, group].any(), name


def test_line_obstacles_leave_a_gap_to_one_side():
    """Every active line pole and blocker: beside it, across the line, the drone box fits on at least one
    side (lateral or, for a blocker, above or below), at a gap of the box's reach plus 0.1 m."""
    cfg = _world_cfg(4, {"line_poles": 0.5, "walls": 0.5})
    n, margin = 256, BOX.reach + 0.1
    world = random_world(cfg, n, torch.Generator().manual_seed(0), "cpu")
    slots, sc, ident = _slots(cfg), world.scene, torch.tensor([1.0, 0.0, 0.0, 0.0])
    for name in ("line_poles", "blockers"):
        env, slot = sc.active[:, slots[name]].nonzero(as_tuple=True)
        assert env.numel() > 50, name
        j = slot  # segment j: waypoint j -> j+1
        a, b = world.waypoints.pos_w[env, j], world.waypoints.pos_w[env, j + 1]
        prim = slots[name].start + slot
        q, c, half = sc.quat_w[env, prim], sc.pos_w[env, prim], sc.size[env, prim]
        # the line in the obstacle's frame (x along the segment for both), where it crosses x = 0
        a_l, b_l = (quat_rotate(quat_conj(q), x - c) for x in (a, b))
        t = a_l[:, 0] / (a_l[:, 0] - b_l[:, 0])
        cross = a_l + t.unsqueeze(-1) * (b_l - a_l)
        if name == "blockers":  # beside the wall's four edges (half extents y, z)
            sides = [(1, half[:, 1]), (1, -half[:, 1]), (2, half[:, 2]), (2, -half[:, 2])]
        else:  # beside the cylinder (radius half[:, 0], axis local z), across the line
            sides = [(1, half[:, 0]), (1, -half[:, 0])]
        free = torch.zeros(env.numel(), dtype=torch.bool)
        for ax, edge in sides:
            p_l = cross.clone()
            p_l[:, ax] = edge + edge.sign() * margin
            p_w = c + quat_rotate(q, p_l)
            sub = sc.select(env)
            hit = drone_box_collides(sub, p_w, ident.expand(env.numel(), 4), BOX)
            free |= ~hit & ~out_of_bounds(p_w, world.bounds_lo_w[env], world.bounds_hi_w[env])
        assert free.all(), name


def test_low_kind_closes_the_ground_and_the_walls_in():
    cfg = _world_cfg(4, {"low": 0.5}, bounds_lo=[-120, -120, -60], bounds_hi=[120, 120, 100])
    low = cfg.generator.kinds.low
    n = 256
    world = random_world(cfg, n, torch.Generator().manual_seed(0), "cpu")
    kind = _draw(cfg.generator, n, 0)[1]["kind"]
    on = kind == SegmentKind.LOW
    wp = world.waypoints
    boxes = keep_free_boxes(wp.pos_w, wp.quat_w, gate_half_extents(wp.width, wp.height, cfg.obstacles),
                            cfg.generator.kinds.approach)
    eye = torch.eye(3)
    lowest = torch.stack([(boxes.centre_w[..., a] - boxes.support(eye[a])).amin(1) for a in range(3)], -1)
    highest = torch.stack([(boxes.centre_w[..., a] + boxes.support(eye[a])).amax(1) for a in range(3)], -1)
    assert _inside((lowest[on, 2] - world.scene.ground_z[on]), low.ground_gap)
    lo, hi = torch.tensor(cfg.bounds_lo), torch.tensor(cfg.bounds_hi)
    inside = ((lowest - low.bounds_gap[1] > lo) & (highest + low.bounds_gap[1] < hi)).all(-1) & on
    assert inside.sum() > 100
    assert _inside(lowest[inside, :2] - world.bounds_lo_w[inside, :2], low.bounds_gap)
    assert _inside(world.bounds_hi_w[inside] - highest[inside], low.bounds_gap)
    # the other envs keep the paper's ground (2-5 m below the lowest obstacle-free sphere) and walls
    paper = ~on
    assert (world.bounds_hi_w[paper] == hi).all() and (world.bounds_lo_w[paper] == lo).all()
    assert ((wp.pos_w[paper, :, 2] - world.obstacle_free_radius[paper]).amin(1) - world.scene.ground_z[paper]
            >= 2.0 - 1e-4).all()


def test_kind_obstacles_follow_the_density_scale():
    shares = {"line_poles": 0.25, "frames": 0.25, "cages": 0.25, "walls": 0.25}
    for scale, expect_any in (((0.0, 0.0), False), ((2.0, 2.0), True)):
        cfg = _world_cfg(4, shares, obstacles={"num_trees": 0, "num_walls": 0, "density_scale": list(scale)})
        world = random_world(cfg, 128, torch.Generator().manual_seed(0), "cpu")
        extra = world.scene.active[:, 8:]  # after the 8 gate-bar slots of waypoints 1-2
        assert bool(extra.any()) == expect_any
    # at full density every line pole and wall of its kind is placed (a gap is always long enough here)
    kind = _draw(cfg.generator, 128, 0)[1]["kind"]
    slots = _slots(cfg)
    assert world.scene.active[kind == SegmentKind.LINE_POLES][:, slots["line_poles"]].all()
    assert world.scene.active[kind == SegmentKind.WALLS][:, slots["blockers"]].all()
    assert not world.scene.active[kind == SegmentKind.PAPER][:, 8:].any()


def test_frames_hand_computed():
    """A 1.5 m gate at waypoint 1 = (0, 0, 20) of a zigzag-free chain: its box reaches 1.0 m in the plane, so
    the window is 2.0 x 2.0 m and, with a 1.5 m border, the wall 5.0 x 5.0 m, 0.2 m deep, in the gate plane."""
    cfg = _world_cfg(4, {"frames": 1.0}, kinds={"frames": {"border": [1.5, 1.5]}}, size=1.5)
    world = random_world(cfg, 8, torch.Generator().manual_seed(0), "cpu")
    frame = _slots(cfg)["frames"]
    sc = world.scene
    first = slice(frame.start, frame.start + 4)  # the frame of waypoint 1
    assert sc.active[:, frame].all()
    local = quat_rotate(quat_conj(world.waypoints.quat_w[:, 1:2].expand(8, 4, 4)),
                        sc.pos_w[:, first] - world.waypoints.pos_w[:, 1:2])
    assert_close(local[..., 0], torch.zeros(8, 4), atol=1e-5, rtol=0)  # in the gate plane
    outer = (local.abs() + sc.size[:, first]).amax(1)
    inner = (local.abs() - sc.size[:, first]).amax(1)  # the slabs' inner faces: the window
    assert_close(outer, torch.tensor([0.1, 2.5, 2.5]).expand(8, 3), atol=1e-5, rtol=0)
    assert_close(inner[:, 1:], torch.tensor([1.0, 1.0]).expand(8, 2), atol=1e-5, rtol=0)


def test_a_vertical_gate_can_be_a_hole_through_a_floor():
    cfg = _world_cfg(4, {"vertical": 1.0}, kinds={"vertical": {"floor_share": 1.0}})
    n = 128
    world = random_world(cfg, n, torch.Generator().manual_seed(0), "cpu")
    frames = world.scene.active[:, _slots(cfg)["frames"]].reshape(n, 2, 4)
    assert not frames[:, 0].any()  # waypoint 1 is not the vertical one (G = 4: waypoint 2 is)
    assert frames[:, 1].float().mean() > 0.8  # most floors stand (some are dropped near the next gate)
    normal = quat_rotate(world.waypoints.quat_w[:, 2], torch.tensor([1.0, 0.0, 0.0]).expand(n, 3))
    assert_close(normal[:, 2].abs(), torch.ones(n), atol=1e-6, rtol=0)
    assert_close(_axes(world.scene.quat_w[:, _slots(cfg)["frames"].start + 4])[:, :, 0].abs()[:, 2], torch.ones(n),
                 atol=1e-5, rtol=0)  # the floor lies level
