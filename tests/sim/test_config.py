"""SimCfg validation: per-field ranges (via dronerace.cfg) and cross-field rules."""

from __future__ import annotations

import pytest

from dronerace.cfg import update
from dronerace.errors import ConfigError
from dronerace.sim import Integrator, Quadrotor, SimCfg


def test_defaults_are_the_trained_kingfisher_values():
    cfg = SimCfg()
    assert (cfg.dt, cfg.substeps, cfg.body.mass) == (0.004, 10, 0.76)
    assert (cfg.controller.kp, cfg.controller.ki, cfg.controller.kd) == ((70, 70, 125), (0.5, 0.5, 25), (1, 1, 0))
    assert cfg.controller.iterm_limit == 5.0 and cfg.controller.d_lpf_hz == 1000.0


@pytest.mark.parametrize(("data", "message"), [
    ({"dt": -1.0}, r"test.yaml: dt: -1.0 is out of range \[0.0001, 0.05\]"),
    ({"substeps": 0}, r"substeps: 0 is out of range \[1, 100\]"),
    ({"body": {"mass": 500.0}}, r"body.mass: 500.0 is out of range \[0.01, 100\]"),
    ({"controller": {"kp": [70, 70]}}, r"controller.kp: expected 3 values, got 2"),
    ({"rotors": {"time_constant_up": 0.0}}, r"rotors.time_constant_up: 0.0 is out of range"),
    ({"integrator": "midpoint"}, r"integrator: 'midpoint' is not one of euler, rk4"),
    ({"rotor_init": "spinning"}, r"rotor_init: 'spinning' is not one of zero, hover"),
    ({"randomization": {"mass_scale": [0.0, 1.0]}}, r"randomization.mass_scale\[0\]: 0.0 is out of range"),
    ({"bodyy": {}}, r"bodyy: unknown field; did you mean 'body'\?"),
])
def test_out_of_range_values_are_rejected(data, message):
    with pytest.raises(ConfigError, match=message):
        update(SimCfg(), data, "test.yaml")


def test_valid_update_is_applied():
    cfg = update(SimCfg(), {"integrator": "rk4", "floor_z": 0.0, "body": {"mass": 0.8}}, "test")
    assert cfg.integrator is Integrator.RK4 and cfg.floor_z == 0.0 and cfg.body.mass == 0.8


@pytest.mark.parametrize(("data", "message"), [
    ({"randomization": {"mass_scale": [1.2, 0.8]}}, r"randomization.mass_scale: lower bound 1.2 exceeds upper bound 0.8"),
    ({"rotors": {"directions": [1, -1, 0.5, 1]}}, r"rotors.directions: each must be \+1 or -1"),
    ({"controller": {"max_rate_dps": [50, 670, 670]}}, r"max_rate_dps\[0\]: 50 is below center_rate_dps\[0\] = 100"),
])
def test_cross_field_rules_are_checked_at_construction(data, message):
    with pytest.raises(ConfigError, match=message):
        Quadrotor(update(SimCfg(), data, "test"), 1)
