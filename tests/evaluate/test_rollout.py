"""Per-step pieces of the rollout: the record of a step (crash causes, margins), case env configs."""

from types import SimpleNamespace

import pytest
import torch

from dronerace.env.config import STRESS_INIT, Mode, load_env_cfg
from dronerace.env.step_info import StepInfo
from dronerace.evaluate.metrics import CRASH_WITH_NAMES
from dronerace.evaluate.rollout import _step_record, case_env_cfg
from dronerace.evaluate.suites import QUICK, build_cases
from dronerace.world.collision import GROUND, NO_HIT
from dronerace.world.scene import Kind, Scene, Tag


def test_step_record_names_what_was_hit_and_cuts_the_margin_at_the_crash_substep() -> None:
    # env 0 flies into a tree-tagged box (x in [1.2, 2.6], |y|, |z - 5| <= 0.5) and first touches it
    # in substep 2's interval (nose 0.14 m ahead of the centre: 1.14 at x = 1, inside at x = 1.5);
    # env 1 sinks through the ground at z = 0, touching it in substep 1's interval; env 2 touches nothing
    scene = Scene.empty(3, 2)
    scene.active[0, 1] = True
    scene.kind[0, 1] = Kind.BOX
    scene.tag[0, 1] = Tag.TREE
    scene.pos_w[0, 1] = torch.tensor([1.9, 0.0, 5.0])
    scene.size[0, 1] = torch.tensor([0.7, 0.5, 0.5])  # half extents
    scene.ground_z[1] = 0.0
    s = torch.linspace(0.25, 1.0, 4).view(1, 4, 1)
    start = torch.tensor([[0.0, 0.0, 5.0], [0.0, 0.0, 0.3], [0.0, 5.0, 5.0]])
    step = torch.tensor([[2.0, 0.0, 0.0], [0.0, 0.0, -0.6], [1.0, 0.0, 0.0]])
    pos = start.unsqueeze(1) + s * step.unsqueeze(1)  # x: 0.5, 1, 1.5, 2 / z: 0.15, 0, -0.15, -0.3
    trace = SimpleNamespace(pos_w=pos, quat_w=torch.tensor([1.0, 0.0, 0.0, 0.0]).expand(3, 4, 4),
                            vel_w=torch.zeros(3, 4, 3), ang_vel_b=torch.zeros(3, 4, 3), motor_cmd=torch.zeros(3, 4, 4))
    info = StepInfo(trace=trace, termination=torch.tensor([1, 1, -1]), end_substep=torch.tensor([2, 1, 3]),
                    contact_prim=torch.tensor([1, GROUND, NO_HIT]),
                    passed=torch.zeros(3, dtype=torch.long))
    rec = _step_record(scene, info, torch.zeros(3, dtype=torch.long))
    assert [CRASH_WITH_NAMES[c] for c in rec.crash_with.tolist()] == ["tree", "ground", "none"]
    assert rec.crash_substep.tolist() == [2, 1, -1] and rec.end_substep.tolist() == [2, 1, 3]
    # centre margins up to the crash substep only: env 0 0.3 m deep at x = 1.5 (not 0.5 m, to the
    # y/z faces, at x = 2 after the contact), env 1 on the ground at z = 0 (not 0.3 m below), env 2 +inf
    assert rec.clearance.tolist() == pytest.approx([-0.3, 0.0, float("inf")], abs=1e-6)


def test_case_env_cfg() -> None:
    base = load_env_cfg("state")
    level, *_ = build_cases("levels", QUICK, seed=0)
    cfg = case_env_cfg(base, level)
    assert cfg.episode.mode == Mode.SEGMENT and cfg.init == STRESS_INIT
    assert cfg.episode.max_steps == 500  # 20 s at 25 Hz
    assert cfg.world.obstacles.num_walls == 12  # level 1 replaces the state preset's empty world
    (track,) = build_cases("all", QUICK, seed=0, track="kebab")
    cfg = case_env_cfg(base, track)
    assert (cfg.episode.mode, cfg.episode.track, cfg.episode.obstacles) == (Mode.TRACK, "kebab", True)
    assert cfg.episode.max_steps == 1500


def _fly_both(case, policy: str, base, monkeypatch, record: int = 0):
    """``fly_case`` as it runs (finished envs dropped) and with every env stepped to the end (the
    rollout before dropping), with the env-steps each stepped."""
    from dronerace.env import rollout as env_rollout
    from dronerace.env.racing_env import RacingEnv
    from dronerace.evaluate import rollout as eval_rollout

    stepped = [0]
    step = RacingEnv.step

    def counted(self, actions):
        stepped[0] += actions.shape[0]
        return step(self, actions)

    monkeypatch.setattr(RacingEnv, "step", counted)
    dropped = eval_rollout.fly_case(case, policy, base, "cpu", record=record)
    dropped_steps, stepped[0] = stepped[0], 0
    monkeypatch.setattr(eval_rollout, "rollout",
                        lambda *a, **k: env_rollout.rollout(*a, **{**k, "drop_finished": False}))
    full = eval_rollout.fly_case(case, policy, base, "cpu", record=record)
    return dropped, dropped_steps, full, stepped[0]


def _rows_equal(a, b, rows: torch.Tensor) -> bool:
    return all(torch.equal(getattr(a, f)[rows], getattr(b, f)[rows]) for f in vars(a))


def test_dropping_finished_envs_keeps_every_episode_of_a_one_episode_case(monkeypatch) -> None:
    # the shipped depth policy on kebab, 6 drones: the table, the plotted trajectories and the
    # replays are those of stepping all envs to the last one's end, bit for bit; the substep samples'
    # norms and means round by the env's row in the batch (vectorized lanes or the scalar tail),
    # so they agree to float32 rounding
    from dataclasses import replace

    from dronerace.app.evaluate import _base_cfg

    (case,) = build_cases("all", QUICK, seed=5, track="kebab", episodes=6)
    case = replace(case, timeout_s=8.0)
    dropped, n_dropped, full, n_full = _fly_both(case, "shipped", _base_cfg("shipped", None, None), monkeypatch,
                                                 record=2)
    assert _rows_equal(dropped.table, full.table, torch.arange(case.episodes))
    for name in vars(full.samples):
        torch.testing.assert_close(getattr(dropped.samples, name), getattr(full.samples, name), rtol=1e-6, atol=1e-6)
    assert [(t.env, t.index, t.termination) for t in dropped.trajectories] == \
        [(t.env, t.index, t.termination) for t in full.trajectories]
    assert all(torch.equal(a.pos_w, b.pos_w) for a, b in zip(dropped.trajectories, full.trajectories))
    for a, b in zip(dropped.replays, full.replays, strict=True):
        assert (a.env, a.index, a.termination) == (b.env, b.index, b.termination)
        assert all((x is None and y is None) or (x == y).all() for x, y in
                   ((a.pos_w, b.pos_w), (a.actions, b.actions), (a.depth, b.depth)))
    assert int(full.table.steps.sum()) == n_dropped < n_full  # exactly the kept episodes' steps


def test_dropping_finished_envs_keeps_the_first_episodes_of_a_level_case(monkeypatch) -> None:
    # later episodes re-spawn from the shared generator, which the dropped envs no longer draw
    # from: only the first episode of every env is the same with and without dropping
    from dataclasses import replace

    (case,) = build_cases("all", QUICK, seed=1, level=2, tracks_per_level=4, episodes=3)
    case = replace(case, timeout_s=4.0)
    dropped, n_dropped, full, n_full = _fly_both(case, "scripted", load_env_cfg("state"), monkeypatch)
    first = (full.table.index == 0).nonzero().squeeze(-1)
    assert _rows_equal(dropped.table, full.table, first)
    assert torch.equal(dropped.table.env, full.table.env) and torch.equal(dropped.table.index, full.table.index)
    assert int(dropped.table.steps.sum()) == n_dropped < n_full
