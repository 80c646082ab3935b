"""RacingEnv end to end with tiny batches: layout, partial resets, randomize, determinism, events."""

import math

import pytest
import torch

from dronerace.env.config import load_env_cfg
from dronerace.env.observations import POLICY_DIM
from dronerace.env.racing_env import RacingEnv
from dronerace.env.rewards import TERMS
from dronerace.env.terminations import Termination
from dronerace.env.vec_env import RslRlVecEnv
from dronerace.errors import DroneraceError
from dronerace.world.collision import GROUND, NO_HIT, collides_along
from dronerace.world.kind_config import SegmentKind
from dronerace.world.levels import random_world
from dronerace.world.scene import Tag

N = 4
HOVER = -0.45  # throttle stick near hover


def make_env(preset: str = "state", *overrides: str, n: int = N, seed: int = 0) -> RacingEnv:
    return RacingEnv(load_env_cfg(preset, list(overrides)), n, "cpu", seed)


def hover_actions(n: int = N) -> torch.Tensor:
    a = torch.zeros(n, 4)
    a[:, 2] = HOVER
    return a


def place(env: RacingEnv, i: int, pos, vel, target: int) -> None:
    """Put env i's drone at pos with world velocity vel, level, flying toward waypoint ``target``."""
    ids = torch.tensor([i])
    quat = torch.tensor([[1.0, 0.0, 0.0, 0.0]])
    env.quad.reset(ids, torch.tensor([pos]), quat, torch.tensor([vel]), torch.zeros(1, 3))
    env.state.target[i] = target
    env.state.target_dist[i] = (env.world.waypoints.pos_w[i, target] - torch.tensor(pos)).norm()


def facing_gate(env: RacingEnv, i: int, k: int, back: float, speed: float):
    """A position ``back`` m before waypoint k on its axis, and a velocity along its normal."""
    normal = env.world.waypoints.normal_w()[i, k]
    return (env.world.waypoints.pos_w[i, k] - back * normal).tolist(), (speed * normal).tolist()


def test_observation_groups_layout_and_bounds():
    env = make_env("cpu", "camera.width=16", "camera.height=9", "camera.backend=torch")
    for _ in range(3):
        obs, reward, done, extras = env.step(hover_actions())
    assert obs.batch_size == torch.Size([N])
    shapes = {k: tuple(v.shape) for k, v in obs.items()}
    assert shapes == {"policy": (N, POLICY_DIM), "state": (N, 18), "waypoints": (N, 34),
                      "last_action": (N, 4), "depth": (N, 1, 9, 16)}
    assert torch.equal(obs["policy"], torch.cat((obs["state"], obs["waypoints"], obs["last_action"]), -1))
    for key in ("state", "waypoints", "last_action"):
        assert torch.isfinite(obs[key]).all() and (obs[key].abs() <= 1.0).all()
    assert ((obs["depth"] >= 0) & (obs["depth"] <= 1)).all()
    assert reward.shape == (N,) and done.dtype == torch.bool and extras["time_outs"].shape == (N,)


def test_last_action_is_the_applied_action_and_clamped():
    env = make_env()
    a = hover_actions()
    a[:, 0] = 3.0
    obs, _, done, _ = env.step(a)
    alive = ~done
    assert torch.equal(obs["last_action"][alive], a.clamp(-1, 1)[alive])


def test_partial_reset_leaves_other_envs_bit_identical():
    env = make_env("default", "obs.camera=false")
    for _ in range(3):
        env.step(hover_actions())
    before_obs = env.get_observations().clone()
    before = {k: v.clone() for k, v in vars(env.quad.state).items()}
    buffers = {k: getattr(env.state, k).clone() for k in ("target", "target_dist", "last_action", "spawn_pos_w",
                                                    "episode_length_buf")}
    env.reset(torch.tensor([1, 3]))
    keep = torch.tensor([0, 2])
    for k, v in vars(env.quad.state).items():
        assert torch.equal(v[keep], before[k][keep]), k
    for k, v in buffers.items():
        assert torch.equal(getattr(env.state, k)[keep], v[keep]), k
    for k in before_obs.keys():
        assert torch.equal(env.get_observations()[k][keep], before_obs[k][keep]), k
    assert (env.episode_length_buf[torch.tensor([1, 3])] == 0).all()


def test_randomize_changes_tracks_and_keeps_obstacle_origins_out_of_free_spheres():
    env = make_env("default", "obs.camera=false", n=6)
    old = env.world.waypoints.pos_w.clone()
    old_scene = env.world.scene.pos_w.clone()
    old_state = {k: v.clone() for k, v in vars(env.quad.state).items()}
    old_mount = env.state.mount_tilt.clone()
    env.randomize(torch.tensor([0, 1, 2]))
    wps = env.world.waypoints
    assert not torch.equal(wps.pos_w[:3], old[:3]) and not torch.equal(env.state.mount_tilt[:3], old_mount[:3])
    assert torch.equal(wps.pos_w[3:], old[3:]) and torch.equal(env.world.scene.pos_w[3:], old_scene[3:])
    assert torch.equal(env.state.mount_tilt[3:], old_mount[3:])
    for k, v in vars(env.quad.state).items():
        assert torch.equal(v[3:], old_state[k][3:]), k
    env.randomize()
    scene = env.world.scene
    obstacle = scene.active & (scene.tag != int(Tag.GATE))
    assert obstacle.any()
    dist = (scene.pos_w.unsqueeze(2) - wps.pos_w[:, :3].unsqueeze(1)).norm(dim=-1)  # (N, P, 3)
    inside = dist < env.world.obstacle_free_radius[:, :3].unsqueeze(1)
    assert not (inside & obstacle.unsqueeze(-1)).any()


def test_a_redraw_keeps_each_envs_segment_kind():
    env = make_env("state", "world.generator.kinds.zigzag.share=0.5", "world.generator.kinds.vertical.share=0.3", n=6)
    before, drawn_from = env.world.kind.clone(), env.generator.get_state()
    env.randomize(torch.tensor([1, 4]))
    # the redraw's first draws are the worlds' (then mounts, spawns)
    drawn = random_world(env.cfg.world, 2, torch.Generator().set_state(drawn_from), "cpu").kind
    assert torch.equal(env.world.kind[[1, 4]], drawn) and not torch.equal(drawn, before[[1, 4]])
    assert torch.equal(env.world.kind[[0, 2, 3, 5]], before[[0, 2, 3, 5]])
    assert torch.equal(RslRlVecEnv(env).segment_kind, env.world.kind)
    assert (make_env("state").world.kind == SegmentKind.PAPER).all()


def test_same_seed_same_episode_other_seed_differs():
    runs = []
    for seed in (3, 3, 4):
        env = make_env("default", "obs.camera=false", seed=seed)
        g = torch.Generator().manual_seed(0)
        rewards = []
        for _ in range(4):
            a = torch.rand(N, 4, generator=g) * 2 - 1
            obs, r, *_ = env.step(a)
            rewards.append(r)
        runs.append((obs["policy"], torch.stack(rewards)))
    assert torch.equal(runs[0][0], runs[1][0]) and torch.equal(runs[0][1], runs[1][1])
    assert not torch.equal(runs[0][0], runs[2][0])


def test_passing_a_waypoint_pays_and_advances_the_target():
    env = make_env()
    pos, vel = facing_gate(env, 0, 1, back=0.2, speed=10.0)
    place(env, 0, pos, vel, target=1)
    obs, reward, done, extras = env.step(hover_actions())
    assert extras["step"].passed.tolist()[0] == 1 and int(env.state.target[0]) == 2 and not bool(done[0])
    assert env.state.episode_sums["waypoint"][0] == pytest.approx(5.0)
    assert env.state.episode_sums["progress"][0] == 0.0  # zero on the passing step


def test_finishing_ends_the_episode_and_logs_it():
    env = make_env()
    pos, vel = facing_gate(env, 1, 2, back=0.2, speed=10.0)
    place(env, 1, pos, vel, target=2)
    _, reward, done, extras = env.step(hover_actions())
    assert bool(done[1]) and not bool(extras["time_outs"][1])
    log = extras["log"]
    assert set(log) >= {f"Episode_Reward/{t}" for t in TERMS}
    assert log["Episode_Termination/finish"].tolist() == [1.0]
    assert log["Episode_Termination/collision"].tolist() == [0.0]
    assert log["Episode_Reward/waypoint"].tolist() == [5.0]  # the episode's sum, logged before the reset
    assert log["Episode/length_steps"].tolist() == [1.0]
    assert int(env.state.target[1]) == 1 and int(env.episode_length_buf[1]) == 0  # re-spawned


def test_ground_contact_is_a_collision():
    env = make_env("default", "obs.camera=false")
    ground = float(env.world.scene.ground_z[2])
    place(env, 2, [0.0, 0.0, ground + 0.05], [0.0, 0.0, -3.0], target=1)
    _, reward, done, extras = env.step(hover_actions())
    assert bool(done[2]) and extras["log"]["Episode_Termination/collision"].sum() >= 1
    assert extras["step"].termination[2] == Termination.COLLISION and extras["step"].contact_prim[2] == GROUND
    assert reward[2] < -9.0


def test_timeout_is_a_truncation():
    env = make_env("state", "episode.max_steps=2")
    env.step(hover_actions())
    _, _, done, extras = env.step(hover_actions())
    alive = ~(extras["step"].crashed | (extras["step"].termination == Termination.FINISH))
    assert torch.equal(extras["time_outs"], alive) and torch.equal(done, torch.ones(N, dtype=torch.bool))


def test_nan_action_ends_only_that_env():
    ref, env = make_env(), make_env()
    a = hover_actions()
    ref.step(a)
    bad = a.clone()
    bad[0, 1] = math.nan
    _, _, done, extras = env.step(bad)
    invalid = extras["step"].termination == Termination.INVALID_ACTION
    assert bool(invalid[0]) and bool(done[0]) and not invalid[1:].any()
    for k, v in vars(env.quad.state).items():
        if k != "bad_action_count":
            assert torch.equal(v[1:], vars(ref.quad.state)[k][1:]), k


@pytest.mark.parametrize(("bad", "message"), [
    (torch.zeros(N, 3), "shape (4, 4)"),
    (torch.zeros(N, 4, dtype=torch.long), "float tensor"),
    ([[0.0] * 4] * N, "torch tensor"),
])
def test_bad_actions_are_rejected(bad, message):
    with pytest.raises(DroneraceError, match=None) as err:
        make_env().step(bad)
    assert message in str(err.value)


@pytest.mark.parametrize(("args", "message"), [
    (dict(num_envs=0), "num_envs must be a positive integer"),
    (dict(device="tpu"), "device"),
    (dict(seed=1.5), "seed must be an integer"),
    (dict(cfg={"obs": {}}), "cfg must be an EnvCfg"),
])
def test_bad_construction_is_rejected(args, message):
    kwargs = dict(cfg=load_env_cfg("state"), num_envs=2, device="cpu", seed=0) | args
    with pytest.raises(DroneraceError) as err:
        RacingEnv(**kwargs)
    assert message in str(err.value)


def test_bad_env_ids_are_rejected():
    env = make_env()
    for ids, message in ((torch.tensor([N]), "must lie in"), (torch.tensor([0.5]), "integer"),
                         (torch.tensor([1, 1]), "must not repeat")):
        with pytest.raises(DroneraceError) as err:
            env.reset(ids)
        assert message in str(err.value)


def test_randomize_draws_dynamics_only_when_enabled():
    on = make_env("state", "randomize_dynamics=true", "sim.randomization.mass_scale=[0.5, 1.5]")
    off = make_env("state", "sim.randomization.mass_scale=[0.5, 1.5]")
    nominal = on.quad.params.mass.clone()
    on.randomize(torch.tensor([0, 1]))
    off.randomize()
    assert not torch.equal(on.quad.params.mass[:2], nominal[:2])
    assert torch.equal(on.quad.params.mass[2:], nominal[2:])
    assert torch.equal(off.quad.params.mass, nominal)


def test_diverged_pose_ends_the_episode_in_an_empty_world():
    # the state task has no solids, so collision tests are skipped; a NaN pose must still end the env
    env = make_env()
    assert not env._solid and make_env("default", "obs.camera=false", n=1)._solid
    nan = torch.full((1, 3), math.nan)
    env.quad.reset(torch.tensor([0]), nan, torch.tensor([[1.0, 0.0, 0.0, 0.0]]), torch.zeros(1, 3),
                   torch.zeros(1, 3), check=False)
    _, _, done, extras = env.step(hover_actions())
    collided = extras["step"].termination == Termination.COLLISION
    assert bool(collided[0]) and bool(done[0]) and not collided[1:].any()
    assert extras["step"].contact_prim[0] == NO_HIT and extras["step"].contact_substep[0] == 0
    assert torch.isfinite(env.get_observations()["policy"]).all()  # env 0 was re-spawned


def test_track_mode_flies_a_track_with_the_dummy_waypoint_and_rejects_unknown_tracks():
    env = make_env("state", "episode.mode=track", "episode.track=circle", n=2)
    assert env.world.waypoints.num_waypoints == 10 and env.num_tracked == 9  # 9 track waypoints + dummy
    assert not env.world.waypoints.gate[:, -1].any()
    with pytest.raises(DroneraceError) as err:
        make_env("state", "episode.mode=track", "episode.track=nosuch")
    assert "unknown track 'nosuch'" in str(err.value)


def test_track_obstacles_can_be_hidden_keeping_the_gate_frames():
    with_obs = make_env("state", "episode.mode=track", "episode.track=kebab_obstacles", n=1)
    without = make_env("state", "episode.mode=track", "episode.track=kebab_obstacles", "episode.obstacles=false", n=1)
    tags = [env.world.scene.tag[env.world.scene.active] for env in (with_obs, without)]
    assert (tags[0] == int(Tag.TRACK)).any() and not (tags[1] == int(Tag.TRACK)).any()
    assert (tags[0] == int(Tag.GATE)).sum() == (tags[1] == int(Tag.GATE)).sum() > 0


def test_crash_step_rewards_are_taken_at_the_crash_substep():
    # level, rotors off, 10 m/s along +x from 0.21 m inside the +x wall, straight away from the
    # target waypoint (same y, z): the first pose outside is substep 5 (t = 24 ms, x = +0.03 m out);
    # progress counts the 10 m/s x 24 ms = 0.24 m flown away up to it, not the 0.40 m of the whole
    # step (drag takes < 1 mm, gravity's 3 mm drop is perpendicular to the line to the target)
    off = ["perception", "command", "guidance", "waypoint", "timeout", "lin_vel"]
    env = make_env("state", *(f"rewards.weights.{w}=0.0" for w in off), n=1)
    target = env.world.waypoints.pos_w[0, 1]
    pos = [float(env.world.bounds_hi_w[0, 0]) - 0.21, float(target[1]), float(target[2])]
    place(env, 0, pos, [10.0, 0.0, 0.0], target=1)
    _, reward, done, extras = env.step(torch.tensor([[0.0, 0.0, -1.0, 0.0]]))
    info = extras["step"]
    assert info.termination.tolist() == [Termination.OUT_OF_BOUNDS] and bool(done[0])
    assert info.end_substep.tolist() == [5] and info.contact_substep.tolist() == [-1]
    assert float(reward[0]) == pytest.approx(-10.0 - 0.24, abs=1e-3)  # collision -10 + progress -0.24 m


def test_step_info_names_the_primitive_hit_as_the_collision_query_does():
    env = make_env("default", "obs.camera=false", n=2)
    scene = env.world.scene
    prim = int(scene.active[0].nonzero()[-1])
    place(env, 0, scene.pos_w[0, prim].tolist(), [0.0, 0.0, 0.0], target=1)  # at rest inside it
    _, _, done, extras = env.step(hover_actions(2))
    info = extras["step"]
    assert bool(done[0]) and info.termination[0] == Termination.COLLISION and info.contact_substep[0] == 0
    t = info.trace
    hit = collides_along(scene.select(torch.tensor([0])), t.pos_w[:1], t.quat_w[:1], t.prev_pos_w[:1],
                         t.prev_quat_w[:1])
    assert info.contact_prim[0] == hit.prim[0] and bool(scene.active[0, info.contact_prim[0]])


def test_contacts_use_the_configured_drone_box():
    # at rest 0.2 m above the ground under waypoint 0: the default box (bottom 0.01 m below the body
    # origin) stays clear for a step (it sinks < 8 mm); a box 0.6 m tall (bottom 0.285 m below) is in
    # the ground from substep 0
    hits = []
    for box in ([], ["drone_box.size=[0.2869, 0.3238, 0.6]"]):
        env = make_env("default", "obs.camera=false", *box, n=1)
        xy = env.world.waypoints.pos_w[0, 0, :2].tolist()
        place(env, 0, [*xy, float(env.world.scene.ground_z[0]) + 0.2], [0.0, 0.0, 0.0], target=1)
        _, _, _, extras = env.step(hover_actions(1))
        hits.append((int(extras["step"].termination[0]), int(extras["step"].contact_prim[0]),
                     int(extras["step"].contact_substep[0])))
    assert hits[0][0] != Termination.COLLISION
    assert hits[1] == (Termination.COLLISION, GROUND, 0)
