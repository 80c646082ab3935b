"""Per-step pieces of the rollout: crash causes, case env configs."""

from types import SimpleNamespace

import torch

from dronerace.env.config import STRESS_INIT, Mode, load_env_cfg
from dronerace.evaluate.metrics import CRASH_WITH_NAMES
from dronerace.evaluate.rollout import _crash_with, case_env_cfg
from dronerace.evaluate.suites import QUICK, build_cases
from dronerace.world.scene import Kind, Scene, Tag


def test_crash_with_names_what_was_hit() -> None:
    # env 0 flies through a tree-tagged box at x = 1; env 1 sinks through the ground at z = 0;
    # env 2 touches nothing and is not flagged
    scene = Scene.empty(3, 2)
    scene.active[0, 1] = True
    scene.kind[0, 1] = Kind.BOX
    scene.tag[0, 1] = Tag.TREE
    scene.pos_w[0, 1] = torch.tensor([1.0, 0.0, 5.0])
    scene.size[0, 1] = torch.tensor([0.2, 0.5, 0.5])
    scene.ground_z[1] = 0.0
    s = torch.linspace(0.25, 1.0, 4).view(1, 4, 1)
    start = torch.tensor([[0.0, 0.0, 5.0], [0.0, 0.0, 0.3], [0.0, 5.0, 5.0]])
    step = torch.tensor([[2.0, 0.0, 0.0], [0.0, 0.0, -0.6], [1.0, 0.0, 0.0]])
    quat = torch.tensor([1.0, 0.0, 0.0, 0.0])
    trace = SimpleNamespace(pos_w=start.unsqueeze(1) + s * step.unsqueeze(1), quat_w=quat.expand(3, 4, 4),
                            prev_pos_w=start, prev_quat_w=quat.expand(3, 4))
    codes, substep = _crash_with(scene, trace, torch.tensor([True, True, False]))
    assert [CRASH_WITH_NAMES[c] for c in codes.tolist()] == ["tree", "ground", "none"]
    assert substep.tolist() == [1, 1, -1]  # both first touch between the 1st and 2nd substep pose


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
