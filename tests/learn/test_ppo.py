"""RacingPPO: GAE by hand, reward scale and time-outs, value normalization, bounds loss."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from dronerace.learn.config import PolicyCfg, PPOCfg
from dronerace.learn.ppo import RacingPPO, bounds_loss


class _Env:
    num_envs, num_actions = 1, 4


def _alg(ppo: PPOCfg, num_envs: int = 1, steps: int = 3) -> tuple[RacingPPO, TensorDict]:
    obs = TensorDict({"state": torch.zeros(num_envs, 18)}, batch_size=[num_envs])
    env = _Env()
    env.num_envs = num_envs
    cfg = {"obs_groups": {"actor": ["state"], "critic": ["state"]}, "policy": PolicyCfg(), "ppo": ppo,
           "generator": torch.Generator().manual_seed(0), "num_steps_per_env": steps, "multi_gpu": None}
    return RacingPPO.construct_algorithm(obs, env, cfg, "cpu"), obs


def test_gae_matches_hand_computation() -> None:
    alg, obs = _alg(PPOCfg(gamma=0.9, lam=0.5, normalize_value=False, normalize_advantage=False,
                           minibatch_size=3))
    st = alg.storage
    st.rewards[:, 0, 0] = torch.tensor([1.0, 0.0, 2.0])
    st.values[:, 0, 0] = torch.tensor([0.5, 0.2, 0.1])
    st.dones[:, 0, 0] = torch.tensor([0, 1, 0], dtype=torch.uint8)
    alg.critic = lambda _obs: torch.tensor([[0.3]])
    alg.compute_returns(obs)
    # t2: delta = 2 + .9*.3 - .1 = 2.17; t1 (terminal): -0.2; t0: 1 + .9*.2 - .5 + .9*.5*(-.2) = 0.59
    torch.testing.assert_close(st.advantages[:, 0, 0], torch.tensor([0.59, -0.2, 2.17]))
    torch.testing.assert_close(st.returns[:, 0, 0], torch.tensor([1.09, 0.0, 2.27]))


@pytest.mark.parametrize("bootstrap", [False, True])
def test_reward_scale_and_time_outs(bootstrap: bool) -> None:
    alg, obs = _alg(PPOCfg(reward_scale=0.1, gamma=0.5, bootstrap_time_outs=bootstrap, minibatch_size=6), 2)
    alg.act(TensorDict({"state": torch.zeros(2, 18)}, batch_size=[2]))
    value = alg.transition.values.clone()
    alg.process_env_step(obs, torch.tensor([1.0, 2.0]), torch.tensor([1.0, 0.0]),
                         {"time_outs": torch.tensor([True, False])})
    expected = torch.tensor([0.1, 0.2]) + (0.5 * value[:, 0] * torch.tensor([1.0, 0.0]) if bootstrap else 0.0)
    torch.testing.assert_close(alg.storage.rewards[0, :, 0], expected)


def test_bounds_loss_by_hand() -> None:
    mu = torch.tensor([[1.5, -1.3, 0.0, 1.1]])
    # (1.5 - 1.1)^2 + (-1.3 + 1.1)^2 = 0.16 + 0.04
    torch.testing.assert_close(bounds_loss(mu, 1.1), torch.tensor(0.2))


def test_value_normalization_round_trip_and_update() -> None:
    alg, obs = _alg(PPOCfg(minibatch_size=3, num_learning_epochs=1))
    st = alg.storage
    with torch.inference_mode():
        for _ in range(3):
            alg.act(obs)
            alg.process_env_step(obs, torch.tensor([10.0]), torch.tensor([0.0]), {})
        alg.compute_returns(obs)
    returns = st.returns.flatten().clone()
    alg.update()
    norm = alg.value_normalizer
    torch.testing.assert_close(norm.mean, returns.mean().view(1))
    x = torch.tensor([[0.3], [-2.0]])
    torch.testing.assert_close(alg._denormalize(alg._normalize(x)), x)


def test_optimizer_holds_each_parameter_once() -> None:
    alg, _ = _alg(PPOCfg(minibatch_size=3))
    params = alg.optimizer.param_groups[0]["params"]
    assert len(params) == len({id(p) for p in params}) == len(list(alg.actor.parameters()))
