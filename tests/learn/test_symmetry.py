"""Left-right mirror maps: hand values, involution, agreement with the mirrored world, the PPO update."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from dronerace.env.config import ObsCfg
from dronerace.env.observations import drone_state, observed_waypoints
from dronerace.errors import ConfigError
from dronerace.learn.config import PolicyCfg, PPOCfg, Schedule
from dronerace.learn.ppo import RacingPPO
from dronerace.learn.symmetry import (ObservationMirror, action_mirror, flat_depth_mirror, state_mirror,
                                      waypoints_mirror)
from dronerace.sensors.camera import render_depth
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.sim.frames import mirror_y, quat_from_euler, quat_mirror_y
from dronerace.world.scene import Kind, Scene
from dronerace.world.waypoints import Waypoints


def _pose(n: int, g: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    pos = torch.randn(n, 3, generator=g) * 3
    rpy = (torch.rand(n, 3, generator=g) * 2 - 1) * torch.tensor([1.0, 0.7, 3.1])
    return pos, quat_from_euler(rpy[:, 0], rpy[:, 1], rpy[:, 2])


def test_hand_values() -> None:
    assert torch.equal(action_mirror()(torch.tensor([0.1, 0.2, 0.3, 0.4])), torch.tensor([-0.1, 0.2, 0.3, -0.4]))
    # a 2 x 3 image, row-major: each row reversed
    assert flat_depth_mirror(2, 3).index.tolist() == [2, 1, 0, 5, 4, 3]
    # the body y-axis (entries 6-8) flips its x and z components; the rates flip roll and yaw
    state = torch.arange(18, dtype=torch.float32)
    assert state_mirror()(state)[6:9].tolist() == [-6.0, 7.0, -8.0]
    assert state_mirror()(state)[15:].tolist() == [-15.0, 16.0, -17.0]
    # the first waypoint block: corners (+y,+z) <-> (-y,+z) and (-y,-z) <-> (+y,-z)
    wp = waypoints_mirror()(torch.arange(34, dtype=torch.float32))
    assert wp[:5].tolist() == [0.0, 2.0, 1.0, 4.0, 3.0]
    assert wp[5:8].tolist() == [8.0, -9.0, 10.0]  # corner 0's unit vector is corner 1's, y negated


@pytest.mark.parametrize("mirror", [state_mirror(), waypoints_mirror(), action_mirror(), flat_depth_mirror(3, 5)])
def test_every_mirror_is_an_involution(mirror) -> None:
    x = torch.randn(7, mirror.index.numel(), generator=torch.Generator().manual_seed(0))
    assert torch.equal(mirror(mirror(x)), x)


def test_state_of_the_mirrored_drone_is_the_mirrored_state() -> None:
    g = torch.Generator().manual_seed(1)
    pos, quat = _pose(16, g)
    spawn, vel, rates = (torch.randn(16, 3, generator=g) * scale for scale in (1.0, 5.0, 1.0))
    cfg = ObsCfg()
    mirrored = drone_state(mirror_y(pos), mirror_y(spawn), quat_mirror_y(quat), mirror_y(vel),
                           rates * torch.tensor([-1.0, 1.0, -1.0]), cfg)
    torch.testing.assert_close(mirrored, state_mirror()(drone_state(pos, spawn, quat, vel, rates, cfg)))


def test_waypoints_seen_from_the_mirrored_drone_are_the_mirrored_waypoints() -> None:
    g = torch.Generator().manual_seed(2)
    n, gates = 16, 3
    pos, quat = _pose(n, g)
    wp_pos, wp_quat = _pose(n * gates, g)
    size = 1.0 + torch.rand(n, gates, generator=g)

    def observed(flip: bool) -> torch.Tensor:
        p, q = (mirror_y(wp_pos), quat_mirror_y(wp_quat)) if flip else (wp_pos, wp_quat)
        wps = Waypoints(pos_w=p.view(n, gates, 3), quat_w=q.view(n, gates, 4), width=size, height=size.flip(-1),
                        gate=torch.ones(n, gates, dtype=torch.bool))
        drone_pos, drone_quat = (mirror_y(pos), quat_mirror_y(quat)) if flip else (pos, quat)
        return observed_waypoints(drone_pos, drone_quat, wps.pos_w, wps.quat_w, wps.corners_w(),
                                  torch.zeros(n, dtype=torch.long), ObsCfg())

    torch.testing.assert_close(observed(True), waypoints_mirror()(observed(False)))


def test_depth_of_the_mirrored_world_is_the_flipped_image() -> None:
    g = torch.Generator().manual_seed(3)
    n = 4
    scene = Scene.empty(n, 3)
    scene.kind[:] = torch.tensor([Kind.BOX, Kind.CYLINDER, Kind.SPHERE])
    centres = torch.tensor([[4.0, 1.5, 0.3], [6.0, -2.0, -0.5], [3.0, 0.4, 1.0]])
    scene.pos_w[:] = centres + torch.randn(n, 3, 3, generator=g) * 0.3
    _, q = _pose(n * 3, g)
    scene.quat_w[:] = q.view(n, 3, 4)
    scene.size[:] = torch.tensor([[0.5, 1.0, 0.7], [0.3, 1.5, 0.0], [0.6, 0.0, 0.0]])
    scene.active[:] = True
    scene.ground_z[:] = -1.5
    cam_pos, cam_quat = torch.randn(n, 3, generator=g) * 0.2, quat_from_euler(
        torch.full((n,), 0.2), torch.full((n,), -0.3), torch.full((n,), 0.1))
    cfg = CameraCfg(width=12, height=7, backend=Backend.TORCH)
    image = render_depth(scene, cam_pos, cam_quat, cfg)
    mirrored = Scene(kind=scene.kind, pos_w=mirror_y(scene.pos_w), quat_w=quat_mirror_y(scene.quat_w),
                     size=scene.size, active=scene.active, tag=scene.tag, ground_z=scene.ground_z)
    mirrored_image = render_depth(mirrored, mirror_y(cam_pos), quat_mirror_y(cam_quat), cfg)
    assert (image < 1.0).any() and not torch.equal(image, image.flip(-1))  # the test sees something asymmetric
    torch.testing.assert_close(mirrored_image, image.flip(-1), atol=1e-5, rtol=0.0)


def test_groups_without_a_mirror_are_refused() -> None:
    with pytest.raises(ConfigError, match=r"no mirror image of the observation group\(s\) \['latent'\]"):
        ObservationMirror(["latent", "state"], None)  # a DCE latent
    with pytest.raises(ConfigError, match="geometry"):
        ObservationMirror(["state", "geometry"], (2, 3))
    mirror = ObservationMirror(["latent", "state"], (2, 3))
    td = TensorDict({"latent": torch.arange(6.0).view(1, 6), "state": torch.zeros(1, 18),
                     "depth": torch.zeros(1, 1, 2, 3)}, batch_size=[1])
    out = mirror.observations(td)
    assert set(out.keys()) == {"latent", "state"} and out["latent"].tolist() == [[2.0, 1.0, 0.0, 5.0, 4.0, 3.0]]


class _Env:
    num_actions = 4

    def __init__(self, num_envs: int) -> None:
        self.num_envs = num_envs


GROUPS = ["state", "waypoints", "last_action"]


def _alg(num_envs: int, mirror: bool, mirror_loss_coef: float = 0.0) -> RacingPPO:
    ppo = PPOCfg(minibatch_size=num_envs, num_learning_epochs=1, schedule=Schedule.FIXED, normalize_value=False,
                 normalize_advantage=False, mirror_augment=mirror, mirror_loss_coef=mirror_loss_coef)
    obs = TensorDict({"state": torch.zeros(num_envs, 18), "waypoints": torch.zeros(num_envs, 34),
                      "last_action": torch.zeros(num_envs, 4)}, batch_size=[num_envs])
    cfg = {"obs_groups": {"actor": GROUPS, "critic": GROUPS}, "policy": PolicyCfg(hidden_dims=(16, 16)), "ppo": ppo,
           "generator": torch.Generator().manual_seed(0), "num_steps_per_env": 1, "multi_gpu": None}
    return RacingPPO.construct_algorithm(obs, _Env(num_envs), cfg, "cpu")


def _fill(alg: RacingPPO, obs: TensorDict, actions: torch.Tensor, logp: torch.Tensor, target: torch.Tensor) -> None:
    st = alg.storage
    st.observations[0] = obs
    st.actions[0] = actions
    st.actions_log_prob[0] = logp
    st.values[0] = target * 0.5
    st.returns[0] = target
    st.advantages[0] = target - 0.5 * target
    mean, std = actions * 0.9, torch.full_like(actions, 0.3)
    st.distribution_params = (mean.unsqueeze(0), std.unsqueeze(0))


def test_mirror_augmented_update_equals_an_update_on_the_samples_and_their_mirror_images() -> None:
    """One minibatch, one epoch: augmenting N samples is the same step as training on 2N samples that
    are those N and their mirror images with the same targets."""
    g = torch.Generator().manual_seed(4)
    n = 6
    obs = TensorDict({"state": torch.rand(n, 18, generator=g) * 2 - 1, "waypoints": torch.rand(n, 34, generator=g),
                      "last_action": torch.rand(n, 4, generator=g) * 2 - 1}, batch_size=[n])
    actions, logp = torch.rand(n, 4, generator=g) * 2 - 1, -torch.rand(n, 1, generator=g)
    target = torch.randn(n, 1, generator=g)
    augmented, doubled, plain = _alg(n, True), _alg(2 * n, False), _alg(n, False)
    _fill(augmented, obs, actions, logp, target)
    _fill(plain, obs, actions, logp, target)
    m = augmented.mirror
    _fill(doubled, torch.cat((obs, m.observations(obs))), torch.cat((actions, m.actions(actions))),
          torch.cat((logp, logp)), torch.cat((target, target)))
    for alg in (augmented, doubled, plain):
        alg.update()
    for a, d, p in zip(augmented.actor.parameters(), doubled.actor.parameters(), plain.actor.parameters(), strict=True):
        torch.testing.assert_close(a, d)
    assert any(not torch.allclose(a, p) for a, p in zip(augmented.actor.parameters(), plain.actor.parameters()))


def test_mirror_loss_pulls_the_policy_toward_its_mirror_image() -> None:
    """Zero advantages (no surrogate gradient): with the mirror loss the gap between the action mean on
    mirrored observations and the mirrored action mean shrinks; without it, it does not."""
    g = torch.Generator().manual_seed(5)
    n = 32
    obs = TensorDict({"state": torch.rand(n, 18, generator=g) * 2 - 1, "waypoints": torch.rand(n, 34, generator=g),
                      "last_action": torch.rand(n, 4, generator=g) * 2 - 1}, batch_size=[n])
    actions, logp = torch.rand(n, 4, generator=g) * 2 - 1, -torch.rand(n, 1, generator=g)

    def gap(alg: RacingPPO) -> float:
        m = alg.mirror
        with torch.no_grad():
            return float((alg.actor(m.observations(obs)) - m.actions(alg.actor(obs.select(*m.groups)))).square().mean())

    gaps = {}
    for coef in (0.0, 10.0):
        alg = _alg(n, True, coef)
        before = gap(alg)
        for _ in range(30):
            _fill(alg, obs, actions, logp, torch.zeros(n, 1))
            alg.update()
        gaps[coef] = (before, gap(alg))
    assert gaps[10.0][1] < 0.2 * gaps[10.0][0]
    assert gaps[0.0][1] > 0.5 * gaps[0.0][0]
