"""The scripted pursuit pilot flies obstacle-free tracks end to end; fly_track's summary and errors."""

import pytest
import torch

from dronerace.app.fly import fly, fly_track, track_cfg
from dronerace.env.scripted import PursuitCfg, PursuitPilot
from dronerace.errors import DroneraceError
from dronerace.sim.config import SimCfg
from dronerace.sim.controller import hover_throttle


@pytest.mark.slow
def test_scripted_pilot_finishes_the_circle():
    # kebab is flown by test_fly_track_summary_and_plot
    flight = fly(track_cfg("circle", obstacles=False), "scripted")
    assert flight.reason == ["finish"]
    assert flight.gates_passed.tolist() == [8] and flight.num_gates == 8
    assert 0.0 < float(flight.duration_s[0]) < 60.0
    assert 3.0 < float(flight.max_speed[0]) < 15.0


def test_pilot_holds_hover_at_the_aim_point():
    sim = SimCfg()
    pilot = PursuitPilot(sim, PursuitCfg(), "cpu")
    quat = torch.tensor([[1.0, 0.0, 0.0, 0.0]])
    act = pilot.actions(torch.zeros(1, 3), torch.tensor([[0.0, 0.0, 6.0]]), quat, torch.tensor([[0.0, 0.0, 5.0]]))
    # level, climbing at the cruise speed toward an aim straight above: no rates, hover thrust
    assert act[0, [0, 1, 3]].abs().max() < 0.02
    assert act[0, 2].item() == pytest.approx(hover_throttle(sim), abs=0.05)


@pytest.mark.slow
def test_fly_track_summary_and_plot(tmp_path):
    # the shipped "kebab" has no obstacles (kebab_obstacles has them)
    out = tmp_path / "kebab.png"
    text = fly_track("kebab", "scripted", out, "cpu", 0)
    assert "finished (finish)" in text and "gates passed: 4 of 4" in text and "lap time:" in text
    assert out.stat().st_size > 1000


def test_fly_track_without_obstacles_leaves_the_files_obstacles_out(blocked_track):
    """A wall across the line to gate 1: the scripted pilot hits it, and flies through with gates only."""
    blocked = fly_track(str(blocked_track), "scripted", None, "cpu", 0)
    assert "did not finish (collision)" in blocked and "gates passed: 0 of 2" in blocked
    free = fly_track(str(blocked_track), "scripted", None, "cpu", 0, obstacles=False)
    assert "(gates only) with the scripted policy" in free and "gates passed: 0 of 2" not in free


@pytest.mark.parametrize("obstacles", [True, False])
def test_fly_track_plot_draws_the_obstacles_flown(blocked_track, tmp_path, monkeypatch, obstacles):
    import dronerace.app.fly as fly_module
    from dronerace.world.scene import Tag

    drawn = []
    monkeypatch.setattr(fly_module, "track_views", lambda world, *args: drawn.append(world) or "figure")
    monkeypatch.setattr(fly_module, "save_png", lambda *args: None)
    fly_track(str(blocked_track), "scripted", tmp_path / "p.png", "cpu", 0, obstacles=obstacles)
    assert bool((drawn[0].scene.tag == int(Tag.TRACK)).any()) == obstacles  # the wall, only when flown


@pytest.mark.parametrize(("track", "policy", "message"), [
    ("nosuch", "scripted", "unknown track 'nosuch'"),
    ("kebab", "neural", "unknown policy 'neural'; available: scripted"),
])
def test_fly_track_rejects_unknown_names(track, policy, message):
    with pytest.raises(DroneraceError) as err:
        fly_track(track, policy, None, "cpu", 0)
    assert message in str(err.value)


def test_fly_track_with_a_policy_callable_sees_its_camera():
    """A callable policy flies with the env config it was trained with (here: a 9x16 camera)."""
    import torch

    from dronerace.env.config import load_env_cfg

    seen = []

    def act(obs):
        seen.append(tuple(obs["depth"].shape))
        return torch.tensor([[0.0, 0.0, -1.0, 0.0]])  # throttle off: falls to the ground

    base = load_env_cfg("depth", ["sim.compile=false"])
    text = fly_track("kebab", "falling", None, "cpu", 0, act=act, base=base)
    assert "did not finish" in text and "gates passed: 0 of 4" in text
    assert seen and seen[0] == (1, 1, 9, 16)


def test_cli_fly_rejects_a_policy_that_is_not_a_checkpoint(tmp_path, capsys):
    from dronerace.cli import main

    bad = tmp_path / "not_a_checkpoint.pt"
    bad.write_bytes(b"junk")
    assert main(["fly", "--track", "kebab", "--policy", str(bad)]) == 2
    assert "not a readable checkpoint" in capsys.readouterr().err
