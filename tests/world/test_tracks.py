"""Track files: the shipped tracks build worlds; every bad field is rejected with a clear message."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch
import yaml
from torch.testing import assert_close

from dronerace.errors import ConfigError, DroneraceError
from dronerace.sim.frames import quat_from_euler
from dronerace.world.scene import Kind, Tag
from dronerace.world.tracks import list_tracks, load_track

PAPER_TRACKS = {"kebab", "kebab_obstacles", "circle", "circle_obstacles", "turns", "wavy_eight",
                "wavy_eight_obstacles", "simple_stick", "simple_stick_obstacles", "walls", "multistory", "rmua"}


def test_paper_tracks_are_shipped():
    assert PAPER_TRACKS <= set(list_tracks())
    hard = {n for n in list_tracks() if "hard" in load_track(n).suite}
    assert hard == {"wavy_eight_obstacles", "walls", "multistory", "rmua"}


@pytest.mark.parametrize("name", sorted(PAPER_TRACKS))
def test_shipped_track_builds_a_world(name):
    spec = load_track(name)
    world = spec.to_world(2)
    g = len(spec.waypoints)
    assert world.waypoints.pos_w.shape == (2, g, 3) and world.obstacle_free_radius.shape == (2, g)
    assert torch.equal(world.scene.pos_w[0], world.scene.pos_w[1])
    gates = int(world.waypoints.gate[0].sum())
    assert int((world.scene.tag[0] == Tag.GATE).sum()) == 4 * gates
    assert world.scene.active.all()
    assert ((world.scene.tag[0] == Tag.TRACK).sum() > 0) == bool(spec.obstacles)
    assert torch.isfinite(world.scene.pos_w).all() and (world.scene.size >= 0).all()
    assert (world.waypoints.pos_w.abs() <= 20.0 + 1e-6).all()  # inside the training box, as in the paper


def test_kebab_values_and_degrees():
    spec = load_track("kebab_obstacles")
    world = spec.to_world(1)
    assert_close(world.waypoints.pos_w[0, 1], torch.tensor([-10.0, 1.0, 1.6]))
    # waypoint 1: rpy (45, 0, 10) deg -> normal = (cos 10, sin 10, 0)
    assert_close(world.waypoints.normal_w()[0, 1], torch.tensor([math.cos(math.radians(10)),
                                                               math.sin(math.radians(10)), 0.0]), atol=1e-6, rtol=0)
    # the horizontal cylinder (roll 90 deg, yaw 20 deg) lies in the x-y plane, not at a radian-ish angle
    cyl = world.scene.kind[0] == Kind.CYLINDER
    axis = world.scene.quat_w[0, cyl]
    from dronerace.sim.frames import quat_rotate
    z_axes = quat_rotate(axis, torch.tensor([0.0, 0, 1]).expand(len(axis), 3))
    assert_close(z_axes[1, 2], torch.tensor(0.0), atol=1e-6, rtol=0)
    assert_close(world.waypoints.width[0], torch.tensor([1.8, 1.6, 1.8, 2.0, 2.0]))
    assert torch.isinf(world.scene.ground_z).all()


def test_gate_frames_are_hollow_cuboids():
    world = load_track("kebab").to_world(1)
    gate = world.scene.tag[0] == Tag.GATE
    frame = world.scene.size[0, gate][:4]  # waypoint 1: 1.6 m opening, 0.15 m deep, 0.15 m border
    assert_close(frame, torch.tensor([[0.075, 0.95, 0.075], [0.075, 0.95, 0.075],
                                      [0.075, 0.075, 0.8], [0.075, 0.075, 0.8]]))


def test_unknown_track_lists_options():
    with pytest.raises(DroneraceError, match="unknown track 'nope'; shipped tracks: .*kebab"):
        load_track("nope")
    with pytest.raises(DroneraceError, match="track file not found"):
        load_track("/nonexistent/track.yaml")



@pytest.mark.parametrize("tail", ["", "nope.yaml", "FILE"])
def test_a_path_of_any_length_gives_a_short_message(tmp_path: Path, tail: str) -> None:
    """``track show ../../../...`` (a folder, thousands of characters) printed the whole path, a
    2,101-character error (the cli fuzzer at seed 2); a missing file, or a file that is not a track
    (a list), under such a path too."""
    if tail == "FILE":
        (tmp_path / "t.yaml").write_text("[1]\n")
        tail = str(tmp_path / "t.yaml").lstrip("/")  # "../" * 700 climbs to the root first
    long = "../" * 700 + tail
    with pytest.raises(DroneraceError) as err:
        load_track(long)
    assert len(str(err.value)) < 600, len(str(err.value))


GOOD = {
    "waypoints": [{"position": [0, 0, 1], "size": 1.5, "gate": False},
                  {"position": [5, 0, 1], "rpy_deg": [0, 0, 10], "size": [1.5, 2.0]}],
    "obstacles": [{"shape": "box", "position": [2, 0, 1], "size": [1, 1, 1]}],
}


def _write(tmp_path: Path, data) -> Path:
    path = tmp_path / "t.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _with(path: str, value):
    """GOOD with one field (dotted, list indices as numbers) replaced or, for value=KeyError, removed."""
    import copy

    data = copy.deepcopy(GOOD)
    *parents, last = path.split(".")
    node = data
    for p in parents:
        node = node[int(p)] if p.isdigit() else node[p]
    if value is KeyError:
        del node[int(last) if last.isdigit() else last]
    else:
        node[int(last) if last.isdigit() else last] = value
    return data


def test_good_file_loads(tmp_path):
    spec = load_track(_write(tmp_path, GOOD))
    assert spec.name == "t" and len(spec.waypoints) == 2 and spec.waypoints[1].height == 2.0
    assert spec.to_world(1).scene.num_prims == 4 + 1


def test_oversized_track_files_are_refused(tmp_path):
    """A 50 MB track (970k waypoints) exhausted 24 GB of memory (issue)."""
    big = tmp_path / "big.yaml"
    big.write_text("name: big\nwaypoints:\n" + "  - {position: [0, 0, 1], gate: false}\n" * 40_000)
    with pytest.raises(ConfigError, match=r"big.yaml: 1.5 MiB is too large for a config or track file"):
        load_track(big)
    many = tmp_path / "many.yaml"
    many.write_text("name: many\nwaypoints:\n" + "".join(f"  - {{position: [{i}, 0, 1]}}\n" for i in range(1001)))
    with pytest.raises(ConfigError, match=r"waypoints: a track needs 2 to 1000 waypoints, got 1001"):
        load_track(many)


def test_non_utf8_track_file_is_a_clear_error(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"name: caf\xe9\nwaypoints: []\n")
    with pytest.raises(ConfigError, match=r"latin1.yaml: not UTF-8 text \(byte 0xe9 at offset 9\)"):
        load_track(path)


@pytest.mark.parametrize("data, message", [
    (_with("colour", "red"), r"colour: unknown field; allowed: name, "),
    (_with("waypoints.1.speed", 3), r"waypoints\[1\]\.speed: unknown field"),
    (_with("waypoints.0.position", KeyError), r"waypoints\[0\]: missing field 'position'"),
    (_with("waypoints.1.size", KeyError), r"waypoints\[1\]: missing field 'size'"),
    (_with("waypoints.1.size", "big"), r"waypoints\[1\]\.size: expected a number, got 'big'"),
    (_with("waypoints.0.gate", "yes"), r"waypoints\[0\]\.gate: expected true or false"),
    (_with("waypoints.0.position", [0, 0]), r"waypoints\[0\]\.position: expected a list of 3 numbers"),
    (_with("waypoints.1.position", [0, float("nan"), 1]), r"waypoints\[1\]\.position\[1\]: expected a finite number"),
    (_with("waypoints.1.size", -1.0), r"waypoints\[1\]\.size: -1 is out of range \[0\.1, 20\]"),
    (_with("obstacles.0.size", [1, -2, 1]), r"obstacles\[0\]\.size\[1\]: -2 is out of range \[0\.001, 200\]"),
    (_with("waypoints.1.rpy_deg", [0, 0, 400]), r"waypoints\[1\]\.rpy_deg\[2\]: 400 is out of range \[-360, 360\]"),
    (_with("obstacles.0.shape", "pyramid"), r"obstacles\[0\]\.shape: 'pyramid' is not one of box, capsule"),
    (_with("obstacles.0.shape", [1, 2]), r"obstacles\[0\]\.shape: \[1, 2\] is not one of box, capsule"),
    (_with("obstacles.0.radius", 1.0), r"obstacles\[0\]\.radius: unknown field"),
    (_with("waypoints.1", KeyError), r"waypoints: a track needs 2 to 1000 waypoints, got 1"),
    (_with("waypoints", KeyError), r"file: missing field 'waypoints'"),
    (_with("waypoints", {"a": 1}), r"waypoints: expected a list of waypoints"),
    (_with("obstacles.0", 5), r"obstacles\[0\]: expected a mapping, got 5"),
    (_with("suite", ["easy"]), r"suite\[0\]: 'easy' is not one of no_obstacles, obstacles, hard"),
    (_with("ground", True), r"ground: expected a number, got True"),
    (_with("bounds", {"lo": [0, 0, 0], "hi": [1, 1, 0]}), r"bounds\.lo\[2\]: 0 must be below"),
    (_with("obstacles.0", {"shape": "tree", "position": [0, 0, 0], "seed": 1.5}),
     r"obstacles\[0\]\.seed: expected an integer in \[0, 2\^62\]"),
    (_with("obstacles.0", {"shape": "tree", "position": [0, 0, 0], "seed": 2**64}),
     r"obstacles\[0\]\.seed: expected an integer in \[0, 2\^62\], got 18446744073709551616"),
    (_with("obstacles.0", {"shape": "hollow_cuboid", "position": [0, 0, 0], "depth": 0.1, "inner": [2, 2],
                           "outer": [1, 3]}), r"obstacles\[0\]\.outer\[0\]: 1 is smaller than inner\[0\]"),
    ("- just\n- a list\n", r"top level must be a mapping"),
    ("waypoints: [\n", r"not valid YAML"),
])
def test_bad_track_file(tmp_path, data, message):
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError, match=message) as info:
        load_track(path)
    assert str(path) in str(info.value)


def test_start_region_defaults_to_first_waypoint(tmp_path):
    spec = load_track(_write(tmp_path, GOOD))
    assert spec.start.pos == (0.0, 0.0, 1.0) and spec.start.spread == 0.0
    spec = load_track(_write(tmp_path, _with("start", {"position": [1, 2, 3], "spread": 0.5})))
    assert spec.start.pos == (1.0, 2.0, 3.0) and spec.start.spread == 0.5


def test_docs_example_loads(tmp_path):
    doc = (Path(__file__).parents[2] / "docs" / "tracks.md").read_text()
    block = doc.split("```yaml\n", 1)[1].split("```", 1)[0]
    spec = load_track(_write(tmp_path, block))
    assert spec.name == "my_track" and len(spec.waypoints) == 3 and spec.ground == 0.0
    assert spec.to_world(1).scene.num_prims == 2 * 4 + 1 + 13


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["waypoints"][1].update(position=[0.0, 0.0, 1.5]),
     r"waypoints\[1\]\.position: 0 m from waypoints\[0\]; consecutive waypoints must be at least 0.1 m apart"),
    (lambda d: d["waypoints"][2].update(position=[99.0, 0.0, 1.5]),
     r"waypoints\[2\]\.position: \(99, 0, 1.5\) lies outside the bounds \(-20, -20, -40\)\.\.\(20, 20, 40\)"),
    (lambda d: d.update(ground=2.0), r"waypoints\[0\]\.position: z = 1.5 m is at or below the ground \(ground = 2 m\)"),
    (lambda d: d.update(start={"position": [0.0, 30.0, 1.5]}), r"start\.position: \(0, 30, 1.5\) lies outside"),
    (lambda d: d.update(obstacles=[{"shape": "sphere", "position": [5.0, 0.0, 1.5], "radius": 0.5}]),
     r"waypoints\[1\]: the drone box there touches a track obstacle"),
])
def test_unflyable_track_geometry_is_refused(tmp_path, edit, message):
    """Tracks no drone can fly used to load silently (issue): each names the offending entry."""
    data = {"name": "t", "waypoints": [{"position": [0.0, 0.0, 1.5], "size": 1.8, "gate": False},
                                       {"position": [5.0, 0.0, 1.5], "size": 1.8},
                                       {"position": [10.0, 0.0, 1.5], "size": 1.8}]}
    edit(data)
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=message):
        load_track(path)


def test_only_obstacles_keeps_the_listed_ones_in_order_and_names_a_bad_index():
    spec = load_track("wavy_eight_obstacles")
    kept = spec.only_obstacles((5, 0))
    assert kept.obstacles == [spec.obstacles[5], spec.obstacles[0]] and kept.waypoints == spec.waypoints
    assert len(spec.obstacles) == 7  # the original is untouched
    with pytest.raises(DroneraceError, match=r"wavy_eight_obstacles\.yaml: no obstacle 7: the file has 7 "
                                             r"obstacles \(indices 0-6\)"):
        spec.only_obstacles((7,))
    with pytest.raises(DroneraceError, match="no obstacle -1"):
        spec.only_obstacles((-1,))


@pytest.mark.parametrize("name", list_tracks())
def test_part_labels_name_every_slot_of_the_scene(name):
    """One label per primitive slot, gates where the scene's tag says gate, obstacles where it says track."""
    spec = load_track(name)
    scene = spec.to_world(1).scene
    labels = spec.part_labels()
    assert len(labels) == scene.num_prims
    gate = [label.startswith("gate ") for label in labels]
    assert gate == (scene.tag[0] == Tag.GATE).tolist()


def test_part_labels_by_hand_and_with_kept_obstacles():
    spec = load_track("walls")  # 7 gates (waypoints 1-7) of 4 boxes each, then 6 one-box walls
    labels = spec.part_labels()
    assert labels[:5] == ["gate 1"] * 4 + ["gate 2"] and labels[27] == "gate 7"
    assert labels[28:] == [f"obstacle {i} (box)" for i in range(6)]
    kept = spec.only_obstacles((4, 1))
    assert kept.part_labels()[28:] == ["obstacle 4 (box)", "obstacle 1 (box)"]
    assert len(kept.part_labels()) == kept.to_world(1).scene.num_prims
    assert kept.only_obstacles((1,)).part_labels()[28:] == ["obstacle 1 (box)"]  # still the file's index
    assert spec.only_obstacles(()).part_labels()[-1] == "gate 7"
    wavy = load_track("wavy_eight_obstacles")  # a wireframe cage is 12 bars, all of them obstacle 1
    assert wavy.only_obstacles((1,)).part_labels().count("obstacle 1 (wireframe)") == 12


def test_mirrored_world_is_the_mirror_image():
    """walls mirrored (y -> -y): twice is the original; gate corners, bounds and contacts mirror."""
    from dronerace.sim.frames import mirror_y, quat_mirror_y
    from dronerace.world.collision import collision_info

    world = load_track("walls").to_world(1)
    world.bounds_lo_w[:] = torch.tensor([-20.0, -15.0, -1.0])
    mirrored = world.mirrored()
    back = mirrored.mirrored()
    assert_close(back.scene.pos_w, world.scene.pos_w)
    assert_close(back.waypoints.quat_w, world.waypoints.quat_w)
    assert mirrored.bounds_lo_w.tolist() == [[-20.0, -20.0, -1.0]] and mirrored.bounds_hi_w[0, 1] == 15.0
    # corners (+y,+z), (-y,+z), (-y,-z), (+y,-z) of the mirrored gate are the mirrored corners 1, 0, 3, 2
    assert_close(mirrored.waypoints.corners_w(), mirror_y(world.waypoints.corners_w())[:, :, [1, 0, 3, 2]])
    # drone poses against the walls: each one touches the mirrored scene where it touched the original
    gen = torch.Generator().manual_seed(0)
    pos = torch.tensor([-8.75, 0.6, 1.5]) + (torch.rand(256, 3, generator=gen) - 0.5) * torch.tensor([1.0, 3.0, 3.0])
    rpy = (torch.rand(256, 3, generator=gen) - 0.5) * 2.0
    quat = quat_from_euler(rpy[:, 0], rpy[:, 1], rpy[:, 2])
    scenes = [w.scene.select(torch.zeros(256, dtype=torch.long)) for w in (world, mirrored)]
    hit = collision_info(scenes[0], pos, quat).prim
    hit_mirrored = collision_info(scenes[1], mirror_y(pos), quat_mirror_y(quat)).prim
    assert 0 < int((hit >= 0).sum()) < 256 and torch.equal(hit >= 0, hit_mirrored >= 0)


# Hostile inputs and faults, second round.

TEXT = """name: t
waypoints:
  - {position: [0, 0, 1], size: 1.5, gate: false}
  - {position: [5, 0, 1], size: SIZE}
obstacles:
  - {shape: box, position: [2, 0, 1], size: [1, 1, 1]}
"""


def test_duplicate_keys_in_a_track_are_refused(tmp_path):
    """A second `obstacles:` silently replaced the first (issue)."""
    path = _write(tmp_path, TEXT.replace("SIZE", "1.5") + "obstacles: []\n")
    with pytest.raises(ConfigError, match=r"t.yaml: line 7: duplicate key 'obstacles' \(first given on line 5\)"):
        load_track(path)
    path = _write(tmp_path, TEXT.replace("SIZE", "1.5, size: 2"))
    with pytest.raises(ConfigError, match=r"t.yaml: line 4: duplicate key 'size'"):
        load_track(path)


def test_anchors_and_aliases_in_a_track_are_refused(tmp_path):
    path = _write(tmp_path, "p: &p [0, 0, 1]\n" + TEXT.replace("SIZE", "1.5"))
    with pytest.raises(ConfigError, match=r"t.yaml: line 1: YAML anchors and aliases are not accepted"):
        load_track(path)


def test_numbers_in_a_track_read_like_config_numbers(tmp_path):
    """`1.5e0` was 'expected a number' in a track while config overrides took it (issue)."""
    spec = load_track(_write(tmp_path, TEXT.replace("SIZE", "1.5e0")))
    assert spec.waypoints[1].width == 1.5
    assert load_track(_write(tmp_path, TEXT.replace("SIZE", "15e-1"))).waypoints[1].width == 1.5


def test_huge_integers_in_a_track_are_clear_errors(tmp_path):
    path = _write(tmp_path, TEXT.replace("SIZE", "9" * 5000))
    with pytest.raises(ConfigError, match=r"t.yaml: line 4: an integer of 5000 digits is too long \(at most 4300\)"):
        load_track(path)
    path = _write(tmp_path, TEXT.replace("SIZE", "9" * 4000))  # Python reads it; no float holds it
    with pytest.raises(ConfigError, match=r"waypoints\[1\]\.size: 9{37}\.\.\. is out of range \[0\.1, 20\]"):
        load_track(path)
    path = _write(tmp_path, TEXT.replace("shape: box, position: [2, 0, 1], size: [1, 1, 1]",
                                         "shape: tree, position: [2, 0, 0], seed: " + "9" * 4000).replace("SIZE", "1"))
    with pytest.raises(ConfigError, match=r"obstacles\[0\]\.seed: expected an integer in \[0, 2\^62\], "
                                          r"got 9{37}\.\.\."):
        load_track(path)


@pytest.mark.parametrize("name, message", [
    ('"' + "n" * 300 + '"', r"name: a track name has 1 to 100 characters, got 300"),
    ('""', r"name: a track name has 1 to 100 characters, got 0"),
    ('"a\\0b"', r"name: 'a\\x00b' holds the control character '\\x00' \(U\+0000\)"),
    ('"a\\nb"', r"name: 'a\\nb' holds the control character '\\n' \(U\+000A\)"),
    ('"' + "x" * 100_000 + '"', r"name: a track name has 1 to 100 characters, got 100000"),
])
def test_track_names_are_printable_and_short(tmp_path, name, message):
    """A 300-character or NUL-holding name was an OSError/ValueError traceback in `track show` (issue)."""
    path = _write(tmp_path, TEXT.replace("name: t", f"name: {name}").replace("SIZE", "1.5"))
    with pytest.raises(ConfigError, match=message) as info:
        load_track(path)
    assert str(path) in str(info.value) and len(str(info.value)) < len(str(path)) + 200
    assert load_track(_write(tmp_path, TEXT.replace("name: t", "name: ../../etc/π x").replace("SIZE", "1"))
                      ).name == "../../etc/π x"  # any printable text: the file name is made safe where used
