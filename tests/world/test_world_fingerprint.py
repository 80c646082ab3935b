"""Random worlds are a pure function of config and seed: fingerprints pinned across refactors.

The fingerprints were recorded before the world configs moved to ``world/config.py`` and the two
``gate_bar_width`` fields became one; ``depth_block`` (stage 4 with blockers) when blockers were
added, recorded as ``shipped`` until ``depth_union`` replaced it; ``depth_close`` is the release
before's (recorded as ``shipped`` before that); ``depth_union_wide`` (recorded as ``shipped`` until
2026-12-25: blockers, tight segments, the ground near the gates) from the config it was trained with
(its predecessor ``depth_union`` trained the paper's network on the same worlds: the same
fingerprint); ``shipped`` (stage 5 of the structured chain, whose config the shipped interpolation
keeps: those worlds with the structured kinds on a quarter of the tracks) when it shipped. Each
tensor's position-weighted sum must match to 1e-7 (relative): room for last-ulp differences between
CPU vector units, none for a changed draw.

The ``active`` entries of ``level3``, ``level4`` and the three policy worlds were re-pinned when the
obstacle-free spheres got their tolerance (``world.obstacles.ON_SPHERE_TOL``): orbit obstacles placed
at exactly the free radius had been kept or cleared by float rounding, and the then ``shipped`` world's
``active`` differed between an Intel Xeon and an AMD EPYC, most likely for that reason (env 2 has
one, 0.0 m from its sphere on the EPYC; not re-checked on a Xeon); now they are all cleared.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from dronerace.cfg import data_path, load_yaml
from dronerace.learn.config import train_cfg_from_dict
from dronerace.world.config import WorldCfg
from dronerace.world.levels import LEVELS, load_level, random_world
from dronerace.world.world import World

RELEASES = Path(__file__).parents[2] / "experiments" / "one_process"
"""The configs of the releases before the shipped policy (their checkpoints moved out of policies/)."""


def fingerprint(world: World) -> dict[str, float]:
    """Position-weighted float64 sum of every tensor of a world."""
    wp, sc = world.waypoints, world.scene
    tensors = {"wp_pos": wp.pos_w, "wp_quat": wp.quat_w, "wp_width": wp.width, "wp_height": wp.height,
               "wp_gate": wp.gate, "kind": sc.kind, "pos": sc.pos_w, "quat": sc.quat_w, "size": sc.size,
               "active": sc.active, "tag": sc.tag, "ground_z": sc.ground_z, "lo": world.bounds_lo_w,
               "hi": world.bounds_hi_w, "rho": world.obstacle_free_radius}
    # the weights make a sum sensitive to which slot holds which value, not only to the multiset
    return {k: float((v.double() * torch.linspace(1.0, 2.0, v.numel(), dtype=torch.float64).view(v.shape)).sum())
            for k, v in tensors.items()}


def _world(cfg: WorldCfg) -> World:
    return random_world(cfg, 8, torch.Generator().manual_seed(0), "cpu")


EXPECTED: dict[str, dict[str, float]] = {
    'level1': {
        'wp_pos': 1022.4959633325276, 'wp_quat': 20.1448632336889, 'wp_width': 81.07405931718887,
        'wp_height': 80.89215597414201, 'wp_gate': 10.806451612903226, 'kind': 622.5530434782609,
        'pos': 16317.359635790268, 'quat': 451.43120426482034, 'size': 1473.9107187018315,
        'active': 732.8539130434783, 'tag': 920.5704347826088, 'ground_z': 99.85881512505668,
        'lo': -966.9565217391305, 'hi': 966.9565217391305, 'rho': 182.001857696041,
    },
    'level2': {
        'wp_pos': 959.0503490473095, 'wp_quat': -1.3385204722917834, 'wp_width': 81.07405931718887,
        'wp_height': 80.89215597414201, 'wp_gate': 24.0, 'kind': 1241.8767249310029,
        'pos': 36084.7330630132, 'quat': 168.16378314533458, 'size': 2796.4256089620976,
        'active': 1411.0073597056119, 'tag': 1837.6596136154553, 'ground_z': 107.5568357195173,
        'lo': -966.9565217391305, 'hi': 966.9565217391305, 'rho': 162.8018579790669,
    },
    'level3': {
        'wp_pos': 959.0503490473095, 'wp_quat': -1.3385204722917834, 'wp_width': 81.07405931718887,
        'wp_height': 80.89215597414201, 'wp_gate': 24.0, 'kind': 1955.3405284704131,
        'pos': 93882.40701977396, 'quat': 264.1174582104486, 'size': 4905.007759018126,
        'active': 3735.5969482694454, 'tag': 9105.744696687756, 'ground_z': 110.2350263595581,
        'lo': -966.9565217391305, 'hi': 966.9565217391305, 'rho': 162.8018579790669,
    },
    'level4': {
        'wp_pos': 970.285170682598, 'wp_quat': -4.529172350487521, 'wp_width': 81.07405931718887,
        'wp_height': 80.89215597414201, 'wp_gate': 24.0, 'kind': 1955.3405284704131,
        'pos': 93403.88733529294, 'quat': 210.28938681328606, 'size': 4905.007759018126,
        'active': 3737.1503535541497, 'tag': 9105.744696687756, 'ground_z': 87.13740055901663,
        'lo': -966.9565217391305, 'hi': 966.9565217391305, 'rho': 162.8018579790669,
    },
    'default': {
        'wp_pos': 1022.4959633325276, 'wp_quat': 20.1448632336889, 'wp_width': 81.07405931718887,
        'wp_height': 80.89215597414201, 'wp_gate': 10.806451612903226, 'kind': 622.5530434782609,
        'pos': 16317.359635790268, 'quat': 451.43120426482034, 'size': 1473.9107187018315,
        'active': 732.8539130434783, 'tag': 920.5704347826088, 'ground_z': 99.85881512505668,
        'lo': -966.9565217391305, 'hi': 966.9565217391305, 'rho': 182.001857696041,
    },
    'depth_close': {
        'wp_pos': 1716.8218195004897, 'wp_quat': 22.675119097593257, 'wp_width': 104.74222483787129,
        'wp_height': 109.5675627956999, 'wp_gate': 48.0, 'kind': 1957.542711741185,
        'pos': 95268.43899492302, 'quat': -1.8216106133604626, 'size': 4986.5434491457045,
        'active': 2786.102871683024, 'tag': 9112.590330788804, 'ground_z': 128.7474639756339,
        'lo': -3579.130434782609, 'hi': 4073.04347826087, 'rho': 153.36369675778326,
    },
    'depth_block': {
        'wp_pos': 1716.8218195004897, 'wp_quat': 22.675119097593257, 'wp_width': 104.74222483787129,
        'wp_height': 109.5675627956999, 'wp_gate': 48.0, 'kind': 1956.7200862378727,
        'pos': 96338.85071490135, 'quat': 23.148254399427913, 'size': 5090.757491703391,
        'active': 2798.3697448796265, 'tag': 9207.203736974488, 'ground_z': 129.64670957837785,
        'lo': -3579.130434782609, 'hi': 4073.04347826087, 'rho': 153.36369675778326,
    },
    'shipped': {
        'wp_pos': 1608.8860465013065, 'wp_quat': 20.30425092238075, 'wp_width': 104.74222483787129,
        'wp_height': 109.5675627956999, 'wp_gate': 48.0, 'kind': 2044.8115419296664,
        'pos': 106668.38040984218, 'quat': 222.18314394535292, 'size': 7785.629216937956,
        'active': 2128.2013826269913, 'tag': 10819.71265404268, 'ground_z': 172.164516721453,
        'lo': -3579.130434782609, 'hi': 4073.04347826087, 'rho': 153.36369615412772,
    },
    'depth_union_wide': {
        'wp_pos': 1653.9818927841588, 'wp_quat': 25.3812997246756, 'wp_width': 104.74222483787129,
        'wp_height': 109.5675627956999, 'wp_gate': 48.0, 'kind': 1956.7200862378727,
        'pos': 89964.15857986824, 'quat': 35.732361342130304, 'size': 5044.481231690304,
        'active': 2747.9694574200503, 'tag': 9207.203736974488, 'ground_z': 183.7526672908238,
        'lo': -3579.130434782609, 'hi': 4073.04347826087, 'rho': 153.36369675778326,
    },
}


def _check(name: str, world: World) -> None:
    got, want = fingerprint(world), EXPECTED[name]
    assert got.keys() == want.keys()
    for key in got:
        assert got[key] == pytest.approx(want[key], rel=1e-7, abs=1e-9), f"{name}: {key}: {got[key]}"


@pytest.mark.parametrize("level", LEVELS)
def test_level_worlds_are_pinned(level):
    _check(f"level{level}", _world(load_level(level)))


def test_default_world_is_pinned():
    _check("default", _world(WorldCfg()))


POLICY_CONFIGS = {"shipped": data_path("policies"), "depth_union_wide": Path(__file__).parents[2] / "experiments" /
                  "two_process", "depth_block": RELEASES, "depth_close": RELEASES}
"""Where each pinned policy's training config is: the shipped one's in the package, the previous
releases' in experiments/."""


@pytest.mark.parametrize("name", POLICY_CONFIGS)
def test_policy_configs_load_and_give_the_same_worlds(name):
    path = str(POLICY_CONFIGS[name] / f"{name}.config.yaml")
    cfg = train_cfg_from_dict(load_yaml(path), path)
    _check(name, _world(cfg.env.world))
