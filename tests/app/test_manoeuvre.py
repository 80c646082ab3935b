"""``dronerace fly`` scripted manoeuvre: a smoke test with a plot, and its input errors."""

from __future__ import annotations

import math

import pytest

from dronerace.app.manoeuvre import fly_manoeuvre, format_summary
from dronerace.errors import DroneraceError


def test_manoeuvre_flies_takes_off_rolls_and_plots(tmp_path):
    # 3.2 s covers take-off (to 2.5 m), hover and the full 0.6 s roll.
    plot = tmp_path / "fly.png"
    s = fly_manoeuvre(3.2, plot, "cpu", seed=1)
    assert plot.stat().st_size > 10_000 and plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert s["phases"] == ["take-off", "hover", "roll", "recover"]
    assert s["duration_s"] == pytest.approx(3.2)
    assert s["env_steps"] == 80 and s["bad_action_count"] == 0
    assert s["max_altitude_m"] > 2.0 and s["min_altitude_m"] == 0.0  # starts resting on the floor
    assert s["roll_turned_deg"] == pytest.approx(360.0, abs=20.0)  # one full roll (+-20 deg)
    assert all(math.isfinite(v) for v in s["final_pos_w"])
    assert 0.05 <= s["mean_motor_cmd"] <= s["max_motor_cmd"] <= 1.0
    text = format_summary(s)
    assert "final position" in text and "rate tracking" in text and str(plot) in text
    assert fly_manoeuvre(0.4, None, "cpu", seed=1)["final_pos_w"] == fly_manoeuvre(0.4, None, "cpu", seed=1)["final_pos_w"]


@pytest.mark.parametrize(("duration", "message"), [
    (0.0, r"duration must be in \(0, 600\] s, got 0"),
    (-1.0, r"duration must be in \(0, 600\] s"),
    (601.0, r"got 601"),
    (float("nan"), "finite number"),
    ("6", "finite number"),
])
def test_bad_duration(duration, message):
    with pytest.raises(DroneraceError, match=message):
        fly_manoeuvre(duration, None, "cpu", 0)


def test_bad_device():
    with pytest.raises(DroneraceError, match="unknown device 'tpu'"):
        fly_manoeuvre(1.0, None, "tpu", 0)


def test_unwritable_plot_paths(tmp_path):
    with pytest.raises(DroneraceError, match=f"^--plot {tmp_path}/missing/fly.png: the folder {tmp_path}/missing "
                                             "does not exist$"):
        fly_manoeuvre(1.0, tmp_path / "missing" / "fly.png", "cpu", 0)
    (tmp_path / "afile").write_text("x")
    with pytest.raises(DroneraceError, match="afile does not exist$"):
        fly_manoeuvre(1.0, tmp_path / "afile" / "fly.png", "cpu", 0)
    with pytest.raises(DroneraceError, match="is a directory"):
        fly_manoeuvre(1.0, tmp_path, "cpu", 0)
