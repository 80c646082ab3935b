"""Episode metrics on synthetic substep samples with hand-computed answers."""

import math

import pytest
import torch

from dronerace.evaluate.metrics import EPISODE_METRICS, SampleTable, episode_metrics, segment_reduce


def _samples(**overrides: torch.Tensor) -> SampleTable:
    # Two episodes, 2 env steps x 2 substeps each. Episode 1's last step is [2:4].
    base = dict(
        episode=torch.tensor([0, 0, 0, 0, 1, 1, 1, 1]),
        last_step=torch.tensor([False, False, True, True, False, False, True, True]),
        speed=torch.tensor([1.0, 2.0, 3.0, 4.0, 1.0, 1.0, 5.0, 9.0]),
        ang_speed=torch.tensor([0.0, 0.0, 2.0, 2.0, 3.0, 1.0, 40.0, 40.0]),
        motor_cmd=torch.tensor([0.3, 0.3, 0.5, 0.5, 0.2, 0.4, 1.0, 1.0]),
        clearance=torch.tensor([3.0, 2.0, 1.0, 1.5, 2.0, 1.5, 0.3, -0.1]),
        clearance_body=torch.tensor([2.8, 1.8, 0.8, 1.3, 1.8, 1.3, 0.1, -0.3]),
    )
    base.update(overrides)
    return SampleTable(**base)


def test_known_speed_profile_and_crash_drops_last_step() -> None:
    m = episode_metrics(_samples(), crashed=torch.tensor([False, True]))
    assert list(m) == list(EPISODE_METRICS)
    # episode 0 finished: every substep counts
    torch.testing.assert_close(m["speed_mean"], torch.tensor([2.5, 1.0]))
    torch.testing.assert_close(m["speed_max"], torch.tensor([4.0, 1.0]))
    torch.testing.assert_close(m["ang_speed_mean"], torch.tensor([1.0, 2.0]))
    torch.testing.assert_close(m["ang_speed_max"], torch.tensor([2.0, 3.0]))
    torch.testing.assert_close(m["motor_cmd_mean"], torch.tensor([0.4, 0.3]))
    torch.testing.assert_close(m["motor_cmd_max"], torch.tensor([0.5, 0.4]))
    # the margin keeps the crash step
    torch.testing.assert_close(m["safety_margin"], torch.tensor([1.0, -0.1]))
    torch.testing.assert_close(m["safety_margin_body"], torch.tensor([0.8, -0.3]))


def test_not_crashed_keeps_last_step() -> None:
    m = episode_metrics(_samples(), crashed=torch.tensor([False, False]))
    torch.testing.assert_close(m["speed_max"], torch.tensor([4.0, 9.0]))
    torch.testing.assert_close(m["speed_mean"], torch.tensor([2.5, 4.0]))


def test_crash_in_first_step_gives_nan_motion_metrics() -> None:
    s = _samples(last_step=torch.tensor([False, False, True, True, True, True, True, True]))
    m = episode_metrics(s, crashed=torch.tensor([False, True]))
    assert math.isnan(float(m["speed_mean"][1])) and math.isnan(float(m["speed_max"][1]))
    assert float(m["safety_margin"][1]) == pytest.approx(-0.1)


def test_segment_reduce_empty_segment_is_nan() -> None:
    out = segment_reduce(torch.tensor([1.0, 3.0]), torch.tensor([0, 2]), 3, "amax")
    assert out[0] == 1.0 and math.isnan(float(out[1])) and out[2] == 3.0
