"""A track file declares at most MAX_OBSTACLES obstacles and MAX_PRIMS collision primitives (issue
"Hostile inputs and faults, second round": a 1 MiB track of trees took 1 m 45 s and 7 GB to draw)."""

import time

import pytest
import yaml

from dronerace.cli import main
from dronerace.errors import ConfigError
from dronerace.world.trackfile import MAX_OBSTACLES, MAX_PRIMS, PRIMS_PER_SHAPE, SHAPE_FIELDS
from dronerace.world.tracks import _obstacle_prims, list_tracks, load_track

WAYPOINTS = [{"position": [0, 0, 1.5], "size": 1.8, "gate": False}, {"position": [10, 0, 1.5], "size": 1.8}]
SIZES = {"box": {"size": [1, 1, 1]}, "capsule": {"radius": 0.2, "length": 1}, "cylinder": {"radius": 0.2, "length": 1},
         "sphere": {"radius": 0.2}, "wireframe": {"size": [1, 1, 1], "bar": 0.1},
         "hollow_cuboid": {"depth": 0.1, "inner": [1, 1], "outer": [2, 2]}, "tree": {"seed": 3}}


def _write(tmp_path, obstacles, waypoints=WAYPOINTS):
    path = tmp_path / "t.yaml"
    path.write_text(yaml.safe_dump({"waypoints": waypoints, "obstacles": obstacles}))
    return path


def _far(i: int, shape: str) -> dict:
    return {"shape": shape, "position": [-15 + (i % 30), 5 + (i // 30) % 10, 1 + i // 300], **SIZES[shape]}


def test_prims_per_shape_match_the_built_obstacles() -> None:
    from dronerace.world.trackfile import ObstacleSpec

    assert set(PRIMS_PER_SHAPE) == set(SHAPE_FIELDS)
    for shape, n in PRIMS_PER_SHAPE.items():
        o = ObstacleSpec(shape=shape, pos=(0.0, 0.0, 0.0), rpy_deg=(0.0, 0.0, 0.0),
                         params={k: tuple(v) if isinstance(v, list) else v for k, v in SIZES[shape].items()})
        assert _obstacle_prims(o, "cpu").kind.shape[1] == n, shape


def test_the_caps_lie_well_above_every_shipped_track() -> None:
    for name in list_tracks():
        spec = load_track(name)
        assert len(spec.obstacles) * 10 <= MAX_OBSTACLES and len(spec.part_labels()) * 10 <= MAX_PRIMS, name


def test_too_many_obstacles_is_a_clear_error_before_parsing_them(tmp_path) -> None:
    path = _write(tmp_path, [_far(i, "sphere") for i in range(MAX_OBSTACLES + 1)])
    with pytest.raises(ConfigError, match=rf"t.yaml: obstacles: a track has at most {MAX_OBSTACLES} obstacles, "
                                          rf"got {MAX_OBSTACLES + 1}"):
        load_track(path)


def test_too_many_primitives_is_a_clear_error(tmp_path, capsys) -> None:
    trees = MAX_PRIMS // PRIMS_PER_SHAPE["tree"] + 1
    path = _write(tmp_path, [_far(i, "tree") for i in range(trees)])
    t0 = time.perf_counter()
    assert main(["track", "show", str(path), "--out", str(tmp_path / "t.png")]) == 2
    assert time.perf_counter() - t0 < 10  # refused on reading, not after building the scene
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert (f"obstacles: the gate frames and obstacles make {4 + 13 * trees} collision primitives, more than the "
            f"limit of {MAX_PRIMS}") in err
    assert not (tmp_path / "t.png").exists()


def test_a_track_at_the_primitive_cap_loads(tmp_path) -> None:
    spheres = MAX_PRIMS - 4  # one gate frame
    spec = load_track(_write(tmp_path, [_far(i, "sphere") for i in range(min(spheres, MAX_OBSTACLES))]))
    assert len(spec.part_labels()) <= MAX_PRIMS
