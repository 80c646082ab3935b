"""Waypoint generator: hand-computed chain, ranges of the paper (property tests), anchoring, errors."""

from __future__ import annotations

import dataclasses
import math
import re

import pytest
import torch
from hypothesis import Phase, given, settings
from hypothesis import strategies as st
from torch.testing import assert_close

from dronerace.errors import ConfigError
from dronerace.sim.frames import quat_rotate
from dronerace.world.config import ObstacleCfg, SegmentMixCfg, WaypointGenCfg
from dronerace.world.generator import chain_poses, clearance_radius, generate_waypoints

N = 128
BAR_WIDTH = ObstacleCfg().gate_bar_width


def test_chain_hand_computed():
    # waypoint 0 at the origin, identity; segment 0: psi = 90 deg, theta = 0, r = 2 -> (0, 2, 0)
    # segment 1: psi = 0, theta = 90 deg (straight up), r = 3 -> (0, 2, 3)
    # normals: alpha = 0, gamma = 0 -> waypoint 1 faces +y; waypoint 2 faces +z
    h = math.pi / 2
    pos, quat = chain_poses(torch.zeros(1, 3), torch.tensor([[1.0, 0, 0, 0]]),
                            psi=torch.tensor([[h, 0.0]]), theta=torch.tensor([[0.0, h]]),
                            r=torch.tensor([[2.0, 3.0]]), alpha=torch.zeros(1, 2), gamma=torch.zeros(1, 2))
    assert_close(pos[0], torch.tensor([[0.0, 0, 0], [0, 2, 0], [0, 2, 3]]), atol=1e-6, rtol=0)
    x = torch.tensor([1.0, 0, 0]).expand(3, 3)
    assert_close(quat_rotate(quat[0], x), torch.tensor([[1.0, 0, 0], [0, 1, 0], [0, 0, 1]]), atol=1e-6, rtol=0)


def test_chain_alpha_gamma_tilt():
    # flight along +x (psi = theta = 0); alpha = 90 deg, gamma = 30 deg: Rx(90) Ry(30) x = (cos30, sin30, 0)
    pos, quat = chain_poses(torch.zeros(1, 3), torch.tensor([[1.0, 0, 0, 0]]), psi=torch.zeros(1, 1),
                            theta=torch.zeros(1, 1), r=torch.ones(1, 1), alpha=torch.tensor([[math.pi / 2]]),
                            gamma=torch.tensor([[math.pi / 6]]))
    n1 = quat_rotate(quat[0, 1], torch.tensor([1.0, 0, 0]))
    assert_close(n1, torch.tensor([math.sqrt(3) / 2, 0.5, 0.0]), atol=1e-6, rtol=0)
    assert_close(pos[0, 1], torch.tensor([1.0, 0, 0]))


def _angle(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Angle between unit vectors, accurate near 0 (acos is not in float32)."""
    return torch.atan2(torch.cross(a, b, dim=-1).norm(dim=-1), (a * b).sum(-1))


@settings(max_examples=8, deadline=None, phases=(Phase.explicit, Phase.generate))
@given(seed=st.integers(0, 2**31 - 1), psi=st.floats(0.0, 1.5), theta=st.floats(0.0, 1.0),
       gamma=st.floats(0.0, 0.5), r_min=st.floats(0.5, 10.0), r_span=st.floats(0.0, 10.0))
def test_generated_tracks_respect_ranges(seed, psi, theta, gamma, r_min, r_span):
    cfg = WaypointGenCfg(psi_range=(-psi, psi), theta_range=(-theta, theta), gamma_range=(0.0, gamma),
                         r_range=(r_min, r_min + r_span))
    wp, p = generate_waypoints(cfg, N, torch.Generator().manual_seed(seed), "cpu", gate_bar_width=BAR_WIDTH)
    assert wp.pos_w.shape == (N, 4, 3) and p["r"].shape == (N, 3)
    lo, hi = cfg.size_range
    for s in (wp.width, wp.height):
        assert (s >= lo).all() and (s <= hi).all()
    # r in [r_lb, r_ub] and equal to the centre distance
    rho = clearance_radius(wp.width, wp.height, wp.gate, BAR_WIDTH)
    r_lb = torch.clamp_min(rho[:, :-1] + rho[:, 1:], r_min)
    r_ub = torch.clamp_min(r_lb, r_min + r_span)
    eps = 1e-4
    assert (p["r"] >= r_lb - eps).all() and (p["r"] <= r_ub + eps).all()
    assert_close((wp.pos_w[:, 1:] - wp.pos_w[:, :-1]).norm(dim=-1), p["r"], atol=1e-3, rtol=1e-4)
    for name, (a, b) in (("psi", (-psi, psi)), ("theta", (-theta, theta)), ("gamma", (0.0, gamma))):
        assert (p[name] >= a - eps).all() and (p[name] <= b + eps).all(), name
    # consecutive normals differ by at most acos(cos psi cos theta) + gamma
    n = wp.normal_w()
    leave = torch.acos(torch.cos(p["psi"].double()) * torch.cos(p["theta"].double())).float()
    bound = leave + p["gamma"]
    assert (_angle(n[:, :-1], n[:, 1:]) <= bound + 1e-3).all()
    # the flight direction leaves waypoint i at angle acos(cos psi cos theta) from its normal
    d = (wp.pos_w[:, 1:] - wp.pos_w[:, :-1]) / p["r"].unsqueeze(-1)
    assert_close(_angle(n[:, :-1], d), leave, atol=1e-3, rtol=0)
    # the next normal is gamma away from the arrival direction
    assert_close(_angle(d, n[:, 1:]), p["gamma"], atol=2e-3, rtol=0)
    assert_close(wp.pos_w[:, 1], torch.tensor([0.0, 0.0, 20.0]).expand(N, 3), atol=1e-5, rtol=0)


def test_training_defaults_lower_bound_is_six():
    wp, p = generate_waypoints(WaypointGenCfg(), 512, torch.Generator().manual_seed(0), "cpu", gate_bar_width=BAR_WIDTH)
    assert p["r"].min() >= 6.0 and p["r"].max() <= 18.0
    assert (p["alpha"].min() < -2.5) and (p["alpha"].max() > 2.5)  # symmetric alpha as in the code


def test_initial_attitude_ranges():
    from dronerace.sim.frames import quat_to_euler

    wp, _ = generate_waypoints(WaypointGenCfg(), 512, torch.Generator().manual_seed(1), "cpu", gate_bar_width=BAR_WIDTH)
    rpy = quat_to_euler(wp.quat_w[:, 0])
    assert (rpy[:, :2].abs() <= 0.2 + 1e-5).all()
    assert (rpy[:, 2].abs() <= 3.14 + 1e-5).all()


def test_r_lower_bound_from_gate_sizes():
    # 10 m gates with bars: rho = 0.5 * sqrt(200) + sqrt(2) * 0.225 = 7.389 -> r >= 14.78 > r_min
    cfg = WaypointGenCfg(size_range=(10.0, 10.0), gate_flag=1, r_range=(1.0, 2.0))
    _, p = generate_waypoints(cfg, 16, torch.Generator().manual_seed(0), "cpu", gate_bar_width=BAR_WIDTH)
    rho = 0.5 * math.sqrt(200.0) + math.sqrt(2.0) * 0.225
    assert_close(p["r"], torch.full_like(p["r"], 2 * rho))


def test_anchor_and_gate_flag_forcing():
    cfg = WaypointGenCfg(anchor_id=0, anchor_pos=(1.0, 2.0, 3.0), gate_flag=0, num_waypoints=6)
    wp, p = generate_waypoints(cfg, 8, torch.Generator().manual_seed(0), "cpu", gate_bar_width=BAR_WIDTH)
    assert wp.num_waypoints == 6 and p["psi"].shape == (8, 5)
    assert_close(wp.pos_w[:, 0], torch.tensor([1.0, 2.0, 3.0]).expand(8, 3))
    assert not wp.gate.any()
    wp1, _ = generate_waypoints(dataclasses.replace(cfg, gate_flag=1), 8, torch.Generator().manual_seed(0), "cpu", gate_bar_width=BAR_WIDTH)
    assert wp1.gate.all()


def test_deterministic_with_seed(device):
    a, pa = generate_waypoints(WaypointGenCfg(), 32, torch.Generator().manual_seed(5), device, gate_bar_width=BAR_WIDTH)
    b, pb = generate_waypoints(WaypointGenCfg(), 32, torch.Generator().manual_seed(5), device, gate_bar_width=BAR_WIDTH)
    c, _ = generate_waypoints(WaypointGenCfg(), 32, torch.Generator().manual_seed(6), device, gate_bar_width=BAR_WIDTH)
    assert a.pos_w.device.type == torch.device(device).type
    assert torch.equal(a.pos_w, b.pos_w) and torch.equal(a.quat_w, b.quat_w) and torch.equal(pa["r"], pb["r"])
    assert not torch.equal(a.pos_w, c.pos_w)


def _tight(p: dict) -> torch.Tensor:
    """(N,) whether an env's segment came from the mix's ranges (test_tight_segment_mix's disjoint ranges)."""
    return p["psi"].abs().min(dim=1).values > 1.0


def test_tight_segment_mix():
    # disjoint ranges: the generator's |psi| <= 0.3, r >= 6; the mix's |psi| in [1.2, 1.5], r in [3, 4]
    mix = SegmentMixCfg(share=0.5, psi_range=(1.2, 1.5), theta_range=(-0.8, 0.8), gamma_range=(0.6, 0.8),
                        r_range=(3.0, 4.0))
    cfg = WaypointGenCfg(num_waypoints=6, size_range=(1.0, 1.0), gate_flag=0, mix=mix)
    _, p = generate_waypoints(cfg, 2000, torch.Generator().manual_seed(0), "cpu", gate_bar_width=BAR_WIDTH)
    tight = _tight(p)
    assert 0.45 < tight.float().mean() < 0.55  # per env, share 1/2 (2000 envs: 5 standard errors)
    for name, lo, hi in (("psi", 1.2, 1.5), ("theta", -0.8, 0.8), ("gamma", 0.6, 0.8), ("r", 3.0, 4.0)):
        assert (p[name][tight] >= lo - 1e-6).all() and (p[name][tight] <= hi + 1e-6).all(), name
    for name, lo, hi in (("psi", -0.3, 0.3), ("theta", -0.3, 0.3), ("gamma", 0.0, 0.2), ("r", 6.0, 18.0)):
        assert (p[name][~tight] >= lo - 1e-6).all() and (p[name][~tight] <= hi + 1e-6).all(), name
    _, all_tight = generate_waypoints(dataclasses.replace(cfg, mix=dataclasses.replace(mix, share=1.0)), 64,
                                      torch.Generator().manual_seed(0), "cpu", gate_bar_width=BAR_WIDTH)
    assert _tight(all_tight).all()


def test_tight_mix_raises_r_where_gates_would_overlap():
    # 10 m barred gates need 14.78 m between centres (test_r_lower_bound_from_gate_sizes), above the mix's 3-4 m
    cfg = WaypointGenCfg(size_range=(10.0, 10.0), gate_flag=1, mix=SegmentMixCfg(share=1.0, r_range=(3.0, 4.0)))
    _, p = generate_waypoints(cfg, 16, torch.Generator().manual_seed(0), "cpu", gate_bar_width=BAR_WIDTH)
    assert_close(p["r"], torch.full_like(p["r"], 2 * (0.5 * math.sqrt(200.0) + math.sqrt(2.0) * 0.225)))


def test_mix_off_draws_nothing():
    # share 0 (the default) leaves every world of every existing config as it was: same draws
    a, pa = generate_waypoints(WaypointGenCfg(), 64, torch.Generator().manual_seed(3), "cpu", gate_bar_width=BAR_WIDTH)
    g = torch.Generator().manual_seed(3)
    cfg = WaypointGenCfg(mix=SegmentMixCfg(share=0.0, psi_range=(1.0, 1.5)))
    b, pb = generate_waypoints(cfg, 64, g, "cpu", gate_bar_width=BAR_WIDTH)
    assert torch.equal(a.pos_w, b.pos_w) and torch.equal(a.quat_w, b.quat_w) and torch.equal(pa["r"], pb["r"])
    after = torch.Generator().manual_seed(3)
    generate_waypoints(WaypointGenCfg(), 64, after, "cpu", gate_bar_width=BAR_WIDTH)
    assert torch.equal(g.get_state(), after.get_state())


@pytest.mark.parametrize("change, message", [
    (dict(share=1.5), "share: 1.5 is out of range [0, 1]"),
    (dict(psi_range=(1.0, -1.0)), "psi_range: lower bound 1 exceeds upper bound -1"),
    (dict(r_range=(8.0, 3.0)), "r_range: lower bound 8 exceeds"),
])
def test_bad_mix_is_rejected(change, message):
    with pytest.raises(ConfigError, match="SegmentMixCfg: " + re.escape(message)):
        SegmentMixCfg(**change)


@pytest.mark.parametrize("change, message", [
    (dict(psi_range=(0.3, -0.3)), "psi_range: lower bound 0.3 exceeds upper bound -0.3"),
    (dict(r_range=(18.0, 6.0)), "r_range: lower bound 18 exceeds"),
    (dict(anchor_id=4), "anchor_id: 4 must be below num_waypoints (4)"),
])
def test_bad_config_is_rejected_when_built(change, message):
    pattern = message.replace("(", r"\(").replace(")", r"\)")
    with pytest.raises(ConfigError, match="WaypointGenCfg: " + pattern):
        WaypointGenCfg(**change)
    with pytest.raises(ConfigError, match="WaypointGenCfg: " + pattern):
        dataclasses.replace(WaypointGenCfg(), **change)
