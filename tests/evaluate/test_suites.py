"""Suite definitions: cases, sizes, seeds, naming."""

import pytest

from dronerace.errors import DroneraceError
from dronerace.evaluate.suites import FULL, QUICK, build_cases


def test_levels_full_size_is_the_papers() -> None:
    cases = build_cases("levels", FULL, seed=2)
    assert [c.name for c in cases] == ["level-1", "level-2", "level-3", "level-4"]
    assert all(c.num_envs == 100 and c.episodes_per_env == 10 and c.episodes == 1000 for c in cases)
    assert [c.seed for c in cases] == [201, 202, 203, 204]


def test_tracks_and_hard_follow_the_track_tags() -> None:
    tracks = {c.name: c for c in build_cases("tracks", FULL, seed=0)}
    assert set(tracks) == {"kebab", "circle", "turns", "wavy_eight", "simple_stick", "kebab_obstacles",
                           "circle_obstacles", "wavy_eight_obstacles", "simple_stick_obstacles"}
    assert not tracks["kebab"].obstacles and tracks["kebab_obstacles"].obstacles
    assert all(c.episodes == 100 and c.episodes_per_env == 1 for c in tracks.values())
    hard = build_cases("hard", FULL, seed=0)
    assert {c.name for c in hard} == {"multistory", "rmua", "walls", "wavy_eight_obstacles"}
    structured = build_cases("structured", FULL, seed=0)
    assert len(build_cases("all", QUICK, seed=0)) == 4 + len(tracks) + len(hard) + len(structured) == 25


def test_structured_lists_its_hand_made_tracks_with_obstacles_and_all_includes_them() -> None:
    structured = build_cases("structured", FULL, seed=5)
    assert [c.name for c in structured] == ["low_tunnel", "s_bends", "sharp_entry", "slalom", "small_gates",
                                            "spiral_climb", "split_s", "wall_windows"]
    assert all((c.suite, c.track, c.obstacles, c.seed, c.episodes, c.level)
               == ("structured", c.name, True, 5, 100, None) for c in structured)
    in_all = [c for c in build_cases("all", QUICK, seed=5) if c.suite == "structured"]
    assert [(c.name, c.episodes) for c in in_all] == [(c.name, 4) for c in structured]
    gates = build_cases("structured", QUICK, seed=0, without_obstacles=True)
    assert [c.name for c in gates] == [f"{c.name}-gates-only" for c in structured]
    assert not any(c.obstacles for c in gates)
    mirrored = build_cases("structured", QUICK, seed=0, mirror=True)
    assert all(c.mirror and c.name.endswith("-mirror") for c in mirrored) and len(mirrored) == len(structured)


def test_overrides_and_single_cases() -> None:
    (lv,) = build_cases("all", QUICK, seed=9, level=3, tracks_per_level=7, episodes=5)
    assert (lv.name, lv.suite, lv.seed, lv.num_envs, lv.episodes_per_env) == ("level-3", "custom", 9, 7, 5)
    (tr,) = build_cases("all", QUICK, seed=0, track="some/dir/my_track.yaml", episodes=3)
    assert (tr.name, tr.track, tr.episodes, tr.obstacles) == ("my_track", "some/dir/my_track.yaml", 3, True)
    assert all(c.episodes == 2 * 4 for c in build_cases("levels", QUICK, seed=0))


@pytest.mark.parametrize("kwargs, match", [
    ({"suite": "bogus"}, "unknown suite 'bogus'"),
    ({"suite": "all", "level": 0}, "unknown difficulty level 0"),
    ({"suite": "all", "tracks_per_level": 0}, r"tracks_per_level must lie in \[1, 10000\]"),
])
def test_bad_suite_arguments(kwargs: dict, match: str) -> None:
    with pytest.raises(DroneraceError, match=match):
        build_cases(size=QUICK, seed=0, **kwargs)


def test_without_obstacles_flies_the_hard_tracks_and_a_track_with_gates_only() -> None:
    hard = {c.track: c for c in build_cases("hard", FULL, seed=0)}
    gates = build_cases("hard", FULL, seed=0, without_obstacles=True)
    assert {c.name for c in gates} == {f"{t}-gates-only" for t in hard}
    for c in gates:
        assert not c.obstacles and (c.suite, c.seed, c.episodes) == ("hard", 0, hard[c.track].episodes)
    (tr,) = build_cases("all", QUICK, seed=3, track="walls", without_obstacles=True)
    assert (tr.name, tr.track, tr.obstacles, tr.seed) == ("walls-gates-only", "walls", False, 3)


@pytest.mark.parametrize("kwargs", [{"suite": "levels"}, {"suite": "tracks"}, {"suite": "all"},
                                    {"suite": "hard", "level": 2}])
def test_without_obstacles_refuses_cases_it_does_not_apply_to(kwargs: dict) -> None:
    with pytest.raises(DroneraceError, match="--without-obstacles applies to --suite hard or structured, or --track "):
        build_cases(size=QUICK, seed=0, without_obstacles=True, **kwargs)


def test_ablate_flies_gates_only_each_obstacle_alone_then_all() -> None:
    """wavy_eight_obstacles has 7 obstacles: 9 cases, same seed and size, names in file order."""
    cases = build_cases("all", QUICK, seed=2, track="wavy_eight_obstacles", ablate=True)
    name = "wavy_eight_obstacles"
    assert [c.name for c in cases] == [f"{name}-gates-only"] + [f"{name}-only-{i}" for i in range(7)] + [name]
    assert [(c.obstacles, c.only_obstacles) for c in cases] == ([(False, None)] + [(True, (i,)) for i in range(7)]
                                                                + [(True, None)])
    assert {(c.track, c.seed, c.episodes, c.suite) for c in cases} == {("wavy_eight_obstacles", 2, 4, "custom")}


@pytest.mark.parametrize("kwargs, match", [
    ({"suite": "hard"}, "--ablate applies to --track only"),
    ({"suite": "all", "track": "walls", "without_obstacles": True},
     "--ablate applies to --track only, without --without-obstacles"),
    ({"suite": "all", "track": "kebab"}, "the track kebab has no obstacles to leave out"),
])
def test_ablate_refuses_what_it_does_not_apply_to(kwargs: dict, match: str) -> None:
    with pytest.raises(DroneraceError, match=match):
        build_cases(size=QUICK, seed=0, ablate=True, **kwargs)
