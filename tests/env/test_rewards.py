"""Each reward term against hand-computed values; the guidance field on both sides of a gate."""

import math
from dataclasses import fields, replace

import pytest
import torch
from env_factories import make_inputs
from torch.testing import assert_close

from dronerace.env import rewards
from dronerace.env.config import RewardCfg, RewardWeights
from dronerace.env.rewards import TERMS, weighted_terms

CFG = RewardCfg()


def test_terms_weights_and_names_are_one_list():
    assert set(TERMS) == {f.name for f in fields(RewardWeights)}
    assert all(fn.__name__ == name for name, fn in TERMS.items())


def test_progress_gains_distance_and_is_zero_on_a_pass():
    s = make_inputs(prev_target_dist=torch.tensor([5.0, 5.0]), target_dist=torch.tensor([4.0, 1.0]),
                    passed=torch.tensor([0, 1]))
    assert_close(rewards.progress(s, CFG), torch.tensor([1.0, 0.0]))


def test_perception_on_axis_and_at_45_degrees():
    s = make_inputs(target_pos_w=torch.tensor([[10.0, 0, 0], [1.0, 1.0, 0]]))
    expected = torch.tensor([1.0, math.exp(-10.0 * (math.pi / 4) ** 4)])  # exp(-10 * 0.3805) = 0.0223
    assert_close(rewards.perception(s, CFG), expected)


def test_perception_target_at_camera_is_finite():
    s = make_inputs(target_pos_w=torch.zeros(2, 3))
    assert_close(rewards.perception(s, CFG), torch.ones(2))


def test_command_l2_norms():
    s = make_inputs(action=torch.tensor([[0.3, 0.4, 0.9, 0.0], [0.0, 0.0, -1.0, 0.0]]),
                    prev_action=torch.tensor([[0.0, 0.0, 0.9, 0.0], [0.0, 0.0, -1.0, 0.0]]))
    # env 0: ||AER|| = 0.5, ||diff|| = 0.5 -> -4e-4 * 0.5 - 2e-4 * 0.5 = -3e-4
    assert_close(rewards.command(s, CFG), torch.tensor([-3e-4, 0.0]))


def test_collision_timeout_waypoint_indicators():
    s = make_inputs(crashed=torch.tensor([True, False]), timed_out=torch.tensor([False, True]),
                    passed=torch.tensor([2, 0]))
    assert_close(rewards.collision(s, CFG), torch.tensor([1.0, 0.0]))
    assert_close(rewards.timeout(s, CFG), torch.tensor([0.0, 1.0]))
    assert_close(rewards.waypoint(s, CFG), torch.tensor([2.0, 0.0]))


def test_lin_vel_penalizes_lateral_and_backward_only():
    s = make_inputs(vel_b=torch.tensor([[-2.0, 3.0, 5.0], [2.0, 0.0, -4.0]]))
    # env 0: -1e-3 * 9 - 5e-3 * 4 = -0.029; env 1: forward and vertical speed cost nothing
    assert_close(rewards.lin_vel(s, CFG), torch.tensor([-0.029, 0.0]))


@pytest.mark.parametrize(("pos_g", "expected"), [
    # approach side x=-1.5, y=0.5: f=0.5, ellipse=1.5, v=0.2*1.25*1.5=0.375, g=1-exp(-1/3)
    ((-1.5, 0.5, 0.0), -0.25 * (1.0 - math.exp(-0.25 / 0.75))),
    # exit side x=+1.5: k2=0.5, v=0.9375, g=2*exp(-0.25/1.875)
    ((1.5, 0.5, 0.0), -0.25 * 2.0 * math.exp(-0.25 / 1.875)),
    # on the gate centre y=z=0 (the NaN case): g = 1 - exp(0) = 0
    ((0.0, 0.0, 0.0), 0.0),
    # exit side on the axis: f=0.9, g=k1 -> -0.81 * 2
    ((0.3, 0.0, 0.0), -1.62),
    # beyond k0 = 3 m from the plane: no guidance
    ((-3.5, 2.0, 1.0), 0.0),
    ((3.0, 0.2, 0.0), 0.0),
])
def test_guidance_field(pos_g, expected):
    s = make_inputs(n=1, target_pos_g=torch.tensor([pos_g]))
    out = rewards.guidance(s, CFG)
    assert torch.isfinite(out).all()
    assert_close(out, torch.tensor([expected]))


def test_guidance_elliptic_scale_uses_width_and_height():
    # z-offset on a gate 1.5 wide and 3.0 high: ellipse = sqrt(z^2 / (z/h)^2) = h = 3
    s = make_inputs(n=1, target_pos_g=torch.tensor([[-1.5, 0.0, 0.5]]), target_height=torch.tensor([3.0]))
    v = 0.2 * 1.25 * 3.0
    assert_close(rewards.guidance(s, CFG), torch.tensor([-0.25 * (1.0 - math.exp(-0.25 / (2 * v)))]))


def test_weighted_terms_apply_weights_and_zero_switches_off():
    cfg = replace(CFG, weights=replace(CFG.weights, perception=0.0, collision=-3.0))
    s = make_inputs(crashed=torch.tensor([True, False]))
    out = weighted_terms(s, cfg)
    assert set(out) == set(TERMS)
    assert_close(out["collision"], torch.tensor([-3.0, 0.0]))
    assert_close(out["perception"], torch.zeros(2))
