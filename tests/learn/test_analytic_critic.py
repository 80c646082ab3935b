"""The analytic learner's critic (``analytic.critic``, SHAC): targets and window cost by hand, runs, resumes,
two ranks."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import torch
from ranks import alone, same, script, states, torchrun
from resumed import resumed
from tensordict import TensorDict

from dronerace.errors import ConfigError, DroneraceError
from dronerace.learn.analytic_critic import STATE_KEYS, WindowCritic, td_lambda_targets, window_cost
from dronerace.learn.checkpoint import load_checkpoint
from dronerace.learn.config import AnalyticCfg, PolicyCfg, load_train_cfg
from dronerace.learn.policy import load_policy
from dronerace.learn.train import _Session, make_env, train

CRITIC = ["analytic.enabled=true", "analytic.horizon=4", "analytic.backward=surrogate", "analytic.critic=true"]


def test_td_lambda_targets_by_hand() -> None:
    """Env 0 ends its episode in step 1 (its V(s_2), the next episode's start, is never used); env 1 does not."""
    costs = torch.tensor([[1.0, 1.0], [2.0, 1.0], [4.0, 1.0]], dtype=torch.float64)
    next_values = torch.tensor([[10.0, 0.0], [20.0, 4.0], [40.0, 8.0]], dtype=torch.float64)
    ends = torch.tensor([[False, False], [True, False], [False, False]])
    out = td_lambda_targets(costs, next_values, ends, gamma=0.5, lam=0.5)
    # env 0: G2 = 4 + 0.5 * 40 = 24; G1 = 2 (terminal); G0 = 1 + 0.5 * (0.5 * 10 + 0.5 * 2) = 4
    # env 1: G2 = 1 + 0.5 * 8 = 5; G1 = 1 + 0.5 * (0.5 * 4 + 0.5 * 5) = 3.25; G0 = 1 + 0.5 * (0 + 0.5 * 3.25)
    assert torch.allclose(out, torch.tensor([[4.0, 1.8125], [2.0, 3.25], [24.0, 5.0]], dtype=torch.float64))
    # lam 0: one-step targets c + gamma V(s'); lam 1: the discounted costs to the end, then V
    assert torch.allclose(td_lambda_targets(costs, next_values, ends, 0.5, 0.0)[:, 0],
                          torch.tensor([6.0, 2.0, 24.0], dtype=torch.float64))
    assert torch.allclose(td_lambda_targets(costs, next_values, ends, 0.5, 1.0)[:, 1],
                          torch.tensor([1.0 + 0.5 + 0.25 + 0.125 * 8, 1.0 + 0.5 + 0.25 * 8, 1.0 + 0.5 * 8],
                                       dtype=torch.float64))


def test_window_cost_and_its_bootstrap_by_hand() -> None:
    """Env 0 ends in step 1 (the discount restarts), env 1 in the last step (no bootstrap); gamma 0.5."""
    costs = torch.tensor([[1.0, 1.0], [2.0, 1.0], [4.0, 1.0]], dtype=torch.float64, requires_grad=True)
    ends = torch.tensor([[False, False], [True, False], [False, True]])
    tail = torch.tensor([40.0, 40.0], dtype=torch.float64, requires_grad=True)
    out = window_cost(costs, ends, tail, gamma=0.5)
    # env 0: 1 + 0.5 * 2, then a new episode: 4, then 0.5 * V = 20; env 1: 1 + 0.5 + 0.25, no V
    assert torch.allclose(out, torch.tensor([26.0, 1.75], dtype=torch.float64))
    out.sum().backward()
    assert torch.allclose(tail.grad, torch.tensor([0.5, 0.0], dtype=torch.float64))
    assert torch.allclose(costs.grad, torch.tensor([[1.0, 1.0], [0.5, 0.5], [1.0, 0.25]], dtype=torch.float64))


def _critic(**fields) -> tuple[WindowCritic, TensorDict]:
    """A small float64 critic on two groups of 5 observations."""
    gen = torch.Generator().manual_seed(0)
    obs = TensorDict({"state": torch.randn(5, 3, generator=gen, dtype=torch.float64),
                      "waypoints": torch.randn(5, 2, generator=gen, dtype=torch.float64)}, batch_size=[5])
    critic = WindowCritic(obs, ["state", "waypoints"], AnalyticCfg(critic_hidden_dims=(16, 8), **fields),
                          PolicyCfg(), gen)
    critic.net.double()
    return critic, obs


def test_the_tail_value_reaches_the_input_and_not_the_weights() -> None:
    critic, obs = _critic()
    state = obs["state"].clone().requires_grad_(True)
    value = critic.tail_value(TensorDict({"state": state, "waypoints": obs["waypoints"]}, batch_size=[5]))
    value.sum().backward()
    assert all(p.grad is None for p in critic.net.parameters())
    eps, numeric = 1e-6, torch.zeros_like(state)
    for i in range(state.shape[1]):  # central differences of V along each state input, per observation
        step = torch.zeros_like(state)
        step[:, i] = eps
        up, down = (critic.net(TensorDict({"state": obs["state"] + s, "waypoints": obs["waypoints"]},
                                          batch_size=[5])).squeeze(-1) for s in (step, -step))
        numeric[:, i] = (up - down).detach() / (2 * eps)
    assert torch.allclose(state.grad, numeric, atol=1e-8)


def test_the_fit_moves_the_values_toward_the_targets() -> None:
    """Fitting again and again on one window (lam 1, gamma 0: each state's target is its own step cost)."""
    critic, obs = _critic(gamma=0.0, lam=1.0, critic_minibatches=2)
    observations = torch.stack([obs, obs])  # [H + 1 = 2, N = 5]
    costs = torch.arange(5, dtype=torch.float64).view(1, 5)
    ends = torch.zeros(1, 5, dtype=torch.bool)
    first = critic.fit(observations, costs, ends)
    for _ in range(30):
        last = critic.fit(observations, costs, ends)
    assert last[0] < 0.5 * first[0]
    assert torch.allclose(critic.net(obs).squeeze(-1), costs[0], atol=1.0)


def test_the_runner_closes_the_window_with_the_value(tmp_path: Path, tiny: list[str]) -> None:
    """gamma 1 and no crash cost: the loss with a constant V = 2 is the plain loss plus 2 per env
    still flying after the last step, divided by the horizon."""
    cfg = load_train_cfg("state", tiny + CRITIC + ["num_envs=8", "analytic.gamma=1", "analytic.crash_cost=0"])
    runner = _Session(cfg, tmp_path / "run", "cpu", make_env, None).runner
    with torch.no_grad():
        for p in runner.critic.net.parameters():
            p.zero_()
        runner.critic.net.mlp[-1].bias.fill_(2.0)
    x, env_obs, window, _ = runner._fly_window(runner._real_state(), runner.env.get_observations())
    flying = (~window.ends[-1]).double().mean().item()
    assert torch.allclose(window.costs.sum(1).sum() / (8 * 4), window.terms.sum())
    assert math.isclose(runner._critic_loss(window, x, env_obs).item(), window.terms.sum().item() + 2.0 * flying / 4,
                        rel_tol=1e-5, abs_tol=1e-6)


def test_two_iterations_with_the_critic_learn_and_log(tmp_path: Path, tiny: list[str]) -> None:
    run = train("state", tiny + CRITIC + ["run.iterations=2"], run_dir=tmp_path / "run")
    lines = [json.loads(ln) for ln in (run / "progress.jsonl").read_text().splitlines()]
    for key in ("Loss/total", "Loss/grad_norm", "Loss/crash", "Loss/critic", "Loss/value"):
        assert math.isfinite(lines[-1][key]), key
    assert lines[-1]["Loss/critic"] > 0.0
    state = load_checkpoint(run)
    assert all(key in state for key in STATE_KEYS)
    env, _ = make_env(load_train_cfg("state", tiny), 4, "cpu", 0)
    assert load_policy(run)(env.get_observations()).isfinite().all()  # still evaluates as a PPO checkpoint


def test_two_cpu_ranks_keep_one_critic_and_differ_from_one(tmp_path: Path, tiny: list[str]) -> None:
    """torchrun, 2 ranks on gloo: the critic's gradients are averaged like the actor's. One window per
    iteration (4 steps, horizon 4), so iteration 1's critic fit reads rank 0's window alone but for
    rank 1's gradients."""
    run = script(tmp_path, tiny + CRITIC, 2, ("ppo.num_steps_per_env=4",), fake_env=False)
    two = torchrun(run, str(tmp_path / "two"))
    assert two.returncode == 0, two.stderr[-3000:]
    one = alone(run, str(tmp_path / "one"))
    assert one.returncode == 0, one.stderr[-3000:]

    rank0, rank1 = states(tmp_path / "two", 0, 2), states(tmp_path / "two", 1, 2)
    for it, (a, b) in enumerate(zip(rank0, rank1), 1):
        assert a["critic_adam"], "the critic's Adam never stepped"
        for part in ("actor", "critic", "critic_adam"):
            assert same(a, b, part), f"{part} diverged after iteration {it}"
    assert not same(rank0[0], rank0[1], "critic"), "iteration 2's fit left the critic as it was"
    # the single process is rank 0 alone (same seeds, same env, same first window): any difference is rank 1's
    single = states(tmp_path / "one", 0, 1)[0]
    for part in ("actor", "critic"):
        assert not same(single, rank0[0], part), f"rank 1's {part} gradients were ignored"


def test_resume_with_the_critic_continues_bit_for_bit(tmp_path: Path, tiny: list[str]) -> None:
    full = train("state", tiny + CRITIC + ["run.iterations=3", "run.save_interval=1"], run_dir=tmp_path / "full")
    a, b = resumed(full, tmp_path / "part")
    for key in ("actor_state_dict", STATE_KEYS[0]):
        for name, value in a[key].items():
            assert torch.equal(value, b[key][name]), (key, name)
    moments = a[STATE_KEYS[1]]["state"]
    assert moments
    for idx, m in moments.items():
        assert torch.equal(m["exp_avg_sq"], b[STATE_KEYS[1]]["state"][idx]["exp_avg_sq"])


def test_a_ppo_checkpoint_warm_starts_the_actor_and_not_the_critic(tmp_path: Path, tiny: list[str]) -> None:
    ppo = train("state", tiny + ["run.iterations=1"], run_dir=tmp_path / "ppo")
    checkpoint = ppo / "checkpoints" / "model_000001.pt"
    cfg = load_train_cfg("state", tiny + CRITIC + [f"policy.warm_start={checkpoint}"])
    warm = _Session(cfg, tmp_path / "warm", "cpu", make_env, None).runner
    fresh = _Session(load_train_cfg("state", tiny + CRITIC), tmp_path / "fresh", "cpu", make_env, None).runner
    for name, value in load_checkpoint(checkpoint)["actor_state_dict"].items():
        assert torch.equal(warm.alg.actor.state_dict()[name], value), name
    for name, value in fresh.critic.net.state_dict().items():
        assert torch.equal(warm.critic.net.state_dict()[name], value), name
    # and a checkpoint without a critic cannot resume a run with one
    with pytest.raises(DroneraceError, match="analytic.critic: the checkpoint holds no critic"):
        _Session(cfg, tmp_path / "warm", "cpu", make_env, load_checkpoint(checkpoint))


@pytest.mark.parametrize(("overrides", "message"), [
    (["analytic.critic=true"], "analytic.critic: only for the analytic learner; set analytic.enabled=true"),
    (CRITIC + ["analytic.critic_minibatches=17"],
     "analytic.critic_minibatches: 17 exceeds the window's states, num_envs \\* analytic.horizon = 16"),
    (CRITIC + ["analytic.gamma=1.5"], r"analytic.gamma: 1.5 is out of range \[0, 1\]"),
    (CRITIC + ["analytic.crash_cost=-1"], r"analytic.crash_cost: -1.0 is out of range"),
    (CRITIC + ["analytic.critic_hidden_dims=[0]"], r"analytic.critic_hidden_dims\[0\]: 0 is out of range"),
])
def test_critic_config_errors(tiny: list[str], overrides: list[str], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_train_cfg("state", tiny + overrides)
