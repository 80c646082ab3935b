"""The edit log of Scene and Waypoints: assign records the envs, caches follow without being told."""

import torch

from dronerace.env.config import load_env_cfg
from dronerace.env.racing_env import RacingEnv
from dronerace.world.edits import MAX_EDITS, EditLog
from dronerace.world.scene import Scene


def test_assign_bumps_the_version_and_names_the_envs():
    scene, other = Scene.empty(4, 2), Scene.empty(2, 2)
    assert scene.edits.version == 0 and scene.edits.changed_since(0).tolist() == []
    scene.assign(torch.tensor([3, 1]), other)
    scene.assign(torch.tensor([False, True, False, False]), Scene.empty(1, 2))
    assert scene.edits.version == 2
    assert scene.edits.changed_since(0).tolist() == [1, 3]
    assert scene.edits.changed_since(1).tolist() == [1]
    assert scene.edits.changed_since(2).tolist() == []
    assert scene.to("cpu").edits.version == 0  # a new scene starts its own log
    assert scene.select(torch.tensor([0])).edits.version == 0


def test_a_cache_older_than_the_log_rebuilds_everything():
    log = EditLog()
    for i in range(MAX_EDITS + 1):
        log.record(torch.tensor([i % 3]))
    assert log.changed_since(0) is None
    assert log.changed_since(1).tolist() == [0, 1, 2]


def test_env_gate_corners_follow_new_worlds_without_notice():
    env = RacingEnv(load_env_cfg("state"), 3, "cpu", seed=0)
    corners = env.gate_corners_w()
    assert env.gate_corners_w() is corners  # unchanged waypoints: nothing recomputed
    env.randomize(torch.tensor([1]))
    fresh = env.world.waypoints.corners_w()
    assert torch.equal(env.gate_corners_w(), fresh)
    env.close()


def test_bounding_radius_hand_computed_and_refreshed_by_assign():
    """Box half extents (1, 2, 2) -> 3; capsule r 0.5, half length 1 -> 1.5; cylinder r 3, half
    length 4 -> 5; sphere r 2 -> 2. An assign of a bigger box into env 1 refreshes that env only."""
    from dronerace.world.scene import Kind

    scene = Scene.empty(2, 4)
    scene.kind[:] = torch.tensor([Kind.BOX, Kind.CAPSULE, Kind.CYLINDER, Kind.SPHERE])
    scene.size[:] = torch.tensor([[1.0, 2, 2], [0.5, 1, 0], [3, 4, 0], [2, 0, 0]])
    expected = torch.tensor([3.0, 1.5, 5.0, 2.0])
    assert torch.allclose(scene.bounding_radius(), expected.expand(2, 4))
    assert scene.bounding_radius() is scene.bounding_radius()  # cached while unchanged
    bigger = scene.select(torch.tensor([0]))
    bigger.size[0, 0] = torch.tensor([2.0, 4, 4])
    scene.assign(torch.tensor([1]), bigger)
    assert torch.allclose(scene.bounding_radius(), torch.stack((expected, torch.tensor([6.0, 1.5, 5, 2]))))
