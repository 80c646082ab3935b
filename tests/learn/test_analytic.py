"""The analytic-gradient learner: loss terms by hand, the straight-through state, runs and resumes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import torch
from fake_env import fake_factory
from resumed import resumed

from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn import analytic_loss as terms
from dronerace.learn.analytic import decay_gradient, straight_through
from dronerace.learn.checkpoint import load_checkpoint
from dronerace.learn.config import load_train_cfg
from dronerace.learn.policy import load_policy
from dronerace.learn.train import _Session, make_env, train
from dronerace.world.scene import Kind, Scene

ANALYTIC = ["analytic.enabled=true", "analytic.horizon=4"]


def _gate() -> terms.Gate:
    """One gate at (10, 0, 2) facing +x, 2 m wide and 1 m high."""
    return terms.Gate(pos_w=torch.tensor([[10.0, 0.0, 2.0]]), quat_w=torch.tensor([[1.0, 0.0, 0.0, 0.0]]),
                      width=torch.tensor([2.0]), height=torch.tensor([1.0]))


def test_aim_point_is_the_pass_region_moved_through_the_gate() -> None:
    # margin 0.3: the region spans y in [-0.7, 0.7], z in 2 +- 0.2; lead 1 m along +x
    aim = terms.aim_point(torch.tensor([[-3.0, 2.0, 2.5]]), _gate(), margin=0.3, lead=1.0)
    assert torch.allclose(aim, torch.tensor([[11.0, 0.7, 2.2]]))
    inside = terms.aim_point(torch.tensor([[4.0, -0.1, 1.95]]), _gate(), margin=0.3, lead=1.0)
    assert torch.allclose(inside, torch.tensor([[11.0, -0.1, 1.95]]))


def test_progress_is_minus_the_distance_flown_toward_the_aim() -> None:
    pos = torch.tensor([[0.0, 0.0, 2.0], [0.0, 0.0, 2.0]])
    vel = torch.tensor([[3.0, 4.0, 0.0], [3.0, 4.0, 0.0]])
    aim = torch.tensor([[11.0, 0.0, 2.0], [11.0, 0.0, 2.0]])
    out = terms.progress_term(pos, vel, aim, dt=0.04, counts=torch.tensor([True, False]))
    assert torch.allclose(out, torch.tensor([-0.12, 0.0]))  # 3 m/s toward it for 0.04 s; the ended env: 0


def test_barriers_by_hand() -> None:
    assert torch.allclose(terms.barrier(torch.tensor([0.9, 0.3, 0.0, -0.3]), 0.6),
                          torch.tensor([0.0, 0.25, 1.0, 2.25]))
    # bounds x in [0, 10]: 0.5 m from the lower face, radius 0.2 -> gap 0.3 -> 0.25; the others far
    lo, hi = torch.tensor([[0.0, -50.0, -50.0]]), torch.tensor([[10.0, 50.0, 50.0]])
    assert torch.allclose(terms.bounds_term(torch.tensor([[0.5, 0.0, 0.0]]), lo, hi, 0.2, 0.6), torch.tensor([0.25]))
    # ground at 0, sphere radius 0.2 at height 0.5: gap 0.3; no ground (-inf): 0
    ground = terms.ground_term(torch.tensor([[0.0, 0.0, 0.5]] * 2), torch.tensor([0.0, -math.inf]), 0.2, 0.6)
    assert torch.allclose(ground, torch.tensor([0.25, 0.0]))
    assert torch.allclose(terms.smooth_term(torch.tensor([[0.5, 0.0, 0.0, 0.0]]), torch.zeros(1, 4)),
                          torch.tensor([0.25]))
    assert torch.allclose(terms.action_bound_term(torch.tensor([[1.5, -1.2, 0.3, 1.0]])), torch.tensor([0.29]))


def test_obstacle_term_on_a_sphere_and_its_gradient() -> None:
    scene = Scene.empty(1, 3, torch.device("cpu"))
    scene.kind[:] = Kind.SPHERE
    scene.size[0, :, 0] = 1.0  # radius 1 m at the origin; a second sphere far away, a third inactive
    scene.pos_w[0, 1] = torch.tensor([20.0, 0.0, 0.0])
    scene.pos_w[0, 2] = torch.tensor([1.5, 0.1, 0.0])
    scene.active[0, :2] = True
    pos = torch.tensor([[1.5, 0.0, 0.0]], requires_grad=True)
    out = terms.obstacle_term(scene, pos, radius=0.2, safe=0.6)  # gap 0.5 - 0.2 = 0.3
    assert torch.allclose(out, torch.tensor([0.25]))
    out.sum().backward()
    # d/dx (1 - (x - 1.2) / 0.6)^2 = -2 (1 - 0.5) / 0.6
    assert torch.allclose(pos.grad, torch.tensor([[-1.0 / 0.6, 0.0, 0.0]]))
    for empty in (Scene.empty(1, 1, torch.device("cpu")), Scene.empty(1, 0, torch.device("cpu"))):
        assert float(terms.obstacle_term(empty, pos.detach(), 0.2, 0.6)) == 0.0


def test_straight_through_and_decay_keep_the_value_and_scale_the_gradient() -> None:
    real = torch.tensor([1.0, 2.0])
    x = torch.tensor([0.3, -0.7], requires_grad=True)
    y = straight_through(real, 3.0 * x)
    assert torch.equal(y, real)
    z = decay_gradient(y, 0.5)
    assert torch.equal(z, real)
    z.sum().backward()
    assert torch.allclose(x.grad, torch.tensor([1.5, 1.5]))


def test_policy_inputs_from_the_differentiable_state_equal_the_envs(tmp_path: Path, tiny: list[str]) -> None:
    """Through steps, gate passes and resets: the policy sees exactly what the env observes."""
    cfg = load_train_cfg("state", tiny + ANALYTIC + ["num_envs=8"])
    session = _Session(cfg, tmp_path / "run", "cpu", make_env, None)
    runner = session.runner
    x, env_obs = runner._real_state(), runner.env.get_observations()
    resets = 0
    for _ in range(60):
        ours = runner._policy_obs(x, env_obs)
        for group in ("state", "waypoints", "last_action"):
            assert torch.equal(ours[group], env_obs[group]), group
        action = runner.alg.actor(ours) + 0.3 * torch.randn(8, 4)
        x, env_obs, step_terms, _, _ = runner._step(x, action)
        resets += int(runner.racing.episode_length_buf.eq(0).sum())
        assert set(step_terms) == set(terms.TERMS)
    assert resets > 0  # the check covered envs that restarted


@pytest.mark.parametrize("backward", ["simulator", "surrogate"])
def test_two_iterations_learn_and_log(tmp_path: Path, tiny: list[str], backward: str) -> None:
    run = train("state", tiny + ANALYTIC + [f"analytic.backward={backward}", "run.iterations=2"],
                run_dir=tmp_path / "run")
    lines = [json.loads(ln) for ln in (run / "progress.jsonl").read_text().splitlines()]
    assert [ln["iteration"] for ln in lines] == [1, 2]
    for key in (*(f"Loss/{t}" for t in terms.TERMS), "Loss/total", "Loss/grad_norm", "Perf/samples_per_s"):
        assert math.isfinite(lines[-1][key]), key
    assert lines[-1]["Loss/grad_norm"] > 0.0
    assert load_checkpoint(run)["iter"] == 2
    env, _ = make_env(load_train_cfg("state", tiny), 4, "cpu", 0)
    actions = load_policy(run)(env.get_observations())  # evaluates like a PPO checkpoint
    assert actions.shape == (4, 4) and actions.isfinite().all()


def test_resume_continues_bit_for_bit(tmp_path: Path, tiny: list[str]) -> None:
    full = train("state", tiny + ANALYTIC + ["run.iterations=3", "run.save_interval=1"], run_dir=tmp_path / "full")
    a, b = resumed(full, tmp_path / "part")
    for name, value in a["actor_state_dict"].items():
        assert torch.equal(value, b["actor_state_dict"][name]), name
    for idx, moments in a["optimizer_state_dict"]["state"].items():
        assert torch.equal(moments["exp_avg"], b["optimizer_state_dict"]["state"][idx]["exp_avg"])


def test_an_env_without_the_simulator_is_a_clear_error(tmp_path: Path, tiny: list[str]) -> None:
    with pytest.raises(DroneraceError, match="analytic.enabled: needs the racing env"):
        train("state", tiny + ANALYTIC + ["run.iterations=1"], run_dir=tmp_path / "run", env_factory=fake_factory())


def test_the_divergence_advice_names_the_analytic_learning_rate(tmp_path: Path) -> None:
    """Its advice named ppo.learning_rate, which the analytic learner does not read."""
    from types import SimpleNamespace

    from dronerace.learn.train import _Session

    cfg = load_train_cfg("depth_analytic")
    session = SimpleNamespace(cfg=cfg, run_dir=tmp_path, snapshot={"iter": 4},
                              runner=SimpleNamespace(current_learning_iteration=5))
    message = _Session._diverged(session, "Loss/total = nan is")
    assert message.endswith(f"analytic.learning_rate={cfg.analytic.learning_rate / 3:.3g}")
    assert "ppo." not in message


def test_config_errors() -> None:
    with pytest.raises(ConfigError, match="analytic.horizon: 5 does not divide ppo.num_steps_per_env = 8"):
        load_train_cfg("state", ["ppo.num_steps_per_env=8", "ppo.minibatch_size=256", "analytic.enabled=true",
                                 "analytic.horizon=5"])
