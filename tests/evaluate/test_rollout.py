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
