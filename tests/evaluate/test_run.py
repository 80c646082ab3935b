"""End to end: a tiny evaluation with the scripted baseline, its outputs, determinism, bad input."""

import csv
import json
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import torch

from dronerace.app.evaluate import evaluate
from dronerace.errors import DroneraceError


@pytest.fixture(scope="module")
def tiny_run(tiny_track, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("run")
    return evaluate(policy="scripted", out_dir=out, quick=True, seed=3, episodes=2, track=str(tiny_track),
                    progress=False)


def test_outputs(tiny_run: Path) -> None:
    summary = json.loads((tiny_run / "summary.json").read_text())
    (case,) = summary["cases"]
    assert case["case"] == "tiny" and case["episodes"] == 2 and case["suite"] == "custom"
    assert sum(case["terminations"].values()) == 2
    assert case["success"]["trials"] == 2
    with (tiny_run / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and {r["env"] for r in rows} == {"0", "1"}
    for r in rows:
        assert r["termination"] in {"finished", "crashed", "timeout", "out_of_bounds", "invalid_action"}
        speed_max, speed_mean = float(r["speed_max"]), float(r["speed_mean"])
        assert 0 < speed_mean <= speed_max < 30
        assert 0.05 <= float(r["motor_cmd_mean"]) <= float(r["motor_cmd_max"]) <= 1.0
        # the box edge is 3.5 m off the path and the gate frames are closer: a margin in (0, 3.5]
        margin, body = float(r["safety_margin"]), float(r["safety_margin_body"])
        assert body <= margin <= 3.5
        assert (r["crash_with"] != "none") == (r["termination"] == "crashed")
        if r["termination"] == "finished":
            assert float(r["lap_time"]) == pytest.approx(int(r["steps"]) * 0.04)
            assert int(r["gates_passed"]) == 2


def test_report_lists_every_png(tiny_run: Path) -> None:
    class Imgs(HTMLParser):
        count = 0

        def handle_starttag(self, tag, attrs):
            self.count += tag == "img"

    parser = Imgs()
    parser.feed((tiny_run / "report.html").read_text())
    pngs = sorted(p.name for p in tiny_run.glob("*.png"))
    assert pngs == ["custom-tiny.png", "tracks-success.png"]
    assert parser.count == len(pngs)


def test_same_seed_same_summary(tiny_run: Path, tiny_track: Path, tmp_path: Path) -> None:
    again = evaluate(policy="scripted", out_dir=tmp_path, quick=True, seed=3, episodes=2, track=str(tiny_track),
                     progress=False)
    assert (again / "summary.json").read_bytes() == (tiny_run / "summary.json").read_bytes()


def wrong_size_policy(obs):
    """A policy built for the 120-d camera observation."""
    return torch.nn.functional.linear(obs["policy"], torch.zeros(4, 120))


def sized_policy(obs):
    return torch.zeros(obs.batch_size[0], 4)


sized_policy.obs_dims = {"state": (18,), "depth": (1, 36, 64)}


def three_actions(obs):
    return torch.zeros(obs.batch_size[0], 3)


@pytest.mark.parametrize("kwargs, match", [
    ({"track": "no_such_track"}, "unknown track 'no_such_track'"),
    ({"suite": "nope"}, "unknown suite 'nope'"),
    ({"level": 7}, "unknown difficulty level 7"),
    ({"level": 1, "track": "kebab"}, "either --level or --track"),
    ({"episodes": 0, "track": "kebab"}, r"episodes must lie in \[1, 10000\], got 0"),
    ({"episodes": 100_000_000, "track": "kebab"}, r"episodes must lie in \[1, 10000\], got 100000000"),
    ({"policy": "missing/model.pt", "track": "kebab"}, "policy checkpoint missing/model.pt not found"),
    ({"policy": "nowhere", "track": "kebab"}, "unknown policy 'nowhere'"),
    ({"policy": "no_such_module_xyz:f", "track": "kebab"}, "cannot import module"),
    ({"policy": f"{__name__}:nothing", "track": "kebab"}, "has no attribute 'nothing'"),
    ({"policy": f"{__name__}:wrong_size_policy", "track": "kebab"},
     r"policy failed on the env's observation \(policy \(56,\)"),
    ({"policy": f"{__name__}:sized_policy", "track": "kebab"}, "needs observation group 'depth'"),
    ({"policy": f"{__name__}:three_actions", "track": "kebab"}, r"must return a \(1, 4\) AETR tensor, got \(1, 3\)"),
    ({"suite": "levels", "mirror": True}, "--mirror applies to named tracks only"),
    ({"level": 2, "mirror": True}, "--mirror applies to named tracks only"),
])
def test_bad_arguments(kwargs: dict, match: str, tmp_path: Path) -> None:
    args = {"policy": "scripted", "out_dir": tmp_path / "out", "quick": True, "episodes": 1, "progress": False} | kwargs
    with pytest.raises(DroneraceError, match=match):
        evaluate(**args)
    assert not (tmp_path / "out").exists()  # a failed evaluation leaves no empty folder (issue)


def test_cli_eval(tiny_track: Path, tmp_path: Path, capsys) -> None:
    from dronerace.cli import main

    assert main(["eval", "--quick", "--policy", "scripted", "--track", str(tiny_track), "--episodes", "1",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "policy scripted" in out and "| custom | tiny | 1 |" in out and str(tmp_path) in out
    assert main(["eval", "--suite", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown suite 'nope'" in err and "Traceback" not in err
    assert main(["eval", "--suite", "levels", "--without-obstacles", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--without-obstacles applies to --suite hard or structured, or --track only" in err
    assert "Traceback" not in err


def test_without_obstacles_leaves_the_track_files_obstacles_out(blocked_track: Path, tmp_path: Path,
                                                               monkeypatch) -> None:
    """A wall across the line to the first gate: the scripted pilot (straight at the gate) hits it, and
    with --without-obstacles the same flight meets no obstacle (default run directory: ``-gates-only``)."""
    import dronerace.app.evaluate as app

    monkeypatch.setattr(app, "DEFAULT_OUT", tmp_path / "runs")
    cases = {}
    for gates_only in (False, True):
        run = evaluate(policy="scripted", out_dir=None if gates_only else tmp_path / "with", quick=True, seed=0,
                       episodes=2, track=str(blocked_track), progress=False, without_obstacles=gates_only)
        (cases[gates_only],) = json.loads((run / "summary.json").read_text())["cases"]
    assert cases[False]["case"] == "blocked" and cases[False]["crash_with"]["track"] == 2
    assert cases[True]["case"] == "blocked-gates-only" and not cases[True]["obstacles"]
    assert cases[True]["crash_with"]["track"] == 0 and cases[True]["gates_passed"]["mean"] > 0
    assert run == tmp_path / "runs" / "eval-blocked-gates-only-quick-scripted-seed0"


def test_ablate_flies_each_obstacle_of_the_file_alone(blocked_track: Path, tmp_path: Path, monkeypatch,
                                                      capsys) -> None:
    """The wall across the line (obstacle 0) and a sphere 8 m off it (obstacle 1): the scripted pilot
    crashes wherever the wall stands (alone or with the sphere) and nowhere else; default run directory
    ``-ablation``. A CLI call on a track without obstacles exits 2 without a traceback."""
    import dronerace.app.evaluate as app
    from dronerace.cli import main

    track = tmp_path / "two.yaml"
    track.write_text(blocked_track.read_text() + "  - {shape: sphere, position: [3, 8, 1.5], radius: 0.5}\n")
    monkeypatch.setattr(app, "DEFAULT_OUT", tmp_path / "runs")
    run = evaluate(policy="scripted", quick=True, seed=0, episodes=2, track=str(track), progress=False, ablate=True)
    assert run == tmp_path / "runs" / "eval-two-ablation-quick-scripted-seed0"
    crashes = {c["case"]: c["crash_with"]["track"] for c in json.loads((run / "summary.json").read_text())["cases"]}
    assert crashes == {"two-gates-only": 0, "two-only-0": 2, "two-only-1": 0, "two": 2}
    assert main(["eval", "--track", "kebab", "--ablate", "--policy", "scripted", "--out", str(tmp_path / "k")]) == 2
    err = capsys.readouterr().err
    assert "the track kebab has no obstacles to leave out" in err and "Traceback" not in err


def test_crash_part_names_the_file_obstacle_hit(blocked_track: Path, tmp_path: Path) -> None:
    """The wall across the line is the file's obstacle 1 (a sphere 8 m off the line comes first):
    ``crash_part`` names it by its file index when flown with the sphere and when flown alone."""
    lines = blocked_track.read_text().splitlines(keepends=True)
    wall = lines.pop()  # the file's one obstacle, the wall
    track = tmp_path / "sphere_first.yaml"
    track.write_text("".join(lines) + "  - {shape: sphere, position: [3, 8, 1.5], radius: 0.5}\n" + wall)
    run = evaluate(policy="scripted", out_dir=tmp_path / "run", quick=True, seed=0, episodes=2, track=str(track),
                   progress=False, ablate=True)
    parts = {c["case"]: c["crash_part"] for c in json.loads((run / "summary.json").read_text())["cases"]}
    wall_hit = {"obstacle 1 (box)": 2}
    assert parts == {"sphere_first-gates-only": {}, "sphere_first-only-0": {}, "sphere_first-only-1": wall_hit,
                     "sphere_first": wall_hit}
    with (run / "episodes.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if r["case"] == "sphere_first"]
    assert [r["crash_part"] for r in rows] == ["obstacle 1 (box)"] * 2
    assert "<td>obstacle 1 (box) 2</td>" in (run / "report.html").read_text()  # the termination table


def test_mirror_flies_the_mirror_image(blocked_track: Path, tmp_path: Path, monkeypatch) -> None:
    """A track whose gates and wall lie off to its left (+y): the scripted pilot flies the mirror image
    as it flies the track, to the right, with the same outcome; ``-mirror`` names, ``mirror`` column."""
    import dronerace.app.evaluate as app

    monkeypatch.setattr(app, "DEFAULT_OUT", tmp_path / "runs")
    track = tmp_path / "left.yaml"
    track.write_text(blocked_track.read_text().replace(", 0, 1.5]", ", 2, 1.5]"))
    runs = {m: evaluate(policy="scripted", quick=True, seed=0, episodes=2, track=str(track), progress=False,
                        mirror=m, record=1) for m in (False, True)}
    assert runs[True] == tmp_path / "runs" / "eval-left-mirror-quick-scripted-seed0"
    (plain,), (mirrored,) = (json.loads((runs[m] / "summary.json").read_text())["cases"] for m in (False, True))
    assert (plain["case"], plain["mirror"]) == ("left", False)
    assert (mirrored["case"], mirrored["mirror"]) == ("left-mirror", True)
    assert plain["crash_part"] == mirrored["crash_part"] == {"obstacle 0 (box)": 2}
    assert plain["gates_passed"] == mirrored["gates_passed"]
    ys = {}
    for m, run in runs.items():
        (replay,) = (run / "replays").glob("*.npz")
        with np.load(replay) as z:
            ys[m] = z["pos_w"][..., 1]
    assert ys[False].max() > 1.0 and ys[True].min() < -1.0  # the flight goes left, its mirror right
