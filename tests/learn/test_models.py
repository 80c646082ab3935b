"""Actor-critic models: the paper's 120-d shared-trunk network in rsl_rl's model protocol."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from dronerace.learn.config import PolicyCfg, Precision
from dronerace.learn.models import SharedValueModel, TrunkModel, build_actor_critic

GROUPS = {"actor": ["latent", "state", "waypoints", "last_action"],
          "critic": ["latent", "state", "waypoints", "last_action"]}


def _obs(n: int = 5, seed: int = 0) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    dims = {"latent": 64, "state": 18, "waypoints": 34, "last_action": 4}
    return TensorDict({k: torch.randn(n, d, generator=g) for k, d in dims.items()}, batch_size=[n])


def test_shared_trunk_matches_reference_shapes() -> None:
    actor, critic = build_actor_critic(_obs(), GROUPS, 4, PolicyCfg(), torch.Generator().manual_seed(0))
    assert actor.obs_dim == 120
    widths = [m.out_features for m in actor.trunk if isinstance(m, torch.nn.Linear)]
    assert widths == [256, 128, 128, 64]
    assert all(isinstance(m, torch.nn.ELU) for m in list(actor.trunk)[1::2])
    # trunk 30976 + 32896 + 16512 + 8256, mu 260, value 65, log-std 4
    assert sum(p.numel() for p in actor.parameters()) == 88_969
    assert isinstance(critic, SharedValueModel)
    assert list(critic.parameters()) == []
    torch.testing.assert_close(actor.distribution.log_std_param.detach(), torch.zeros(4))


def test_actor_and_critic_outputs() -> None:
    obs = _obs(7)
    actor, critic = build_actor_critic(obs, GROUPS, 4, PolicyCfg(), torch.Generator().manual_seed(0))
    mean = actor(obs)
    assert mean.shape == (7, 4)
    value = critic(obs)
    assert value.shape == (7, 1)
    latent = torch.cat([obs[k] for k in GROUPS["actor"]], -1)
    torch.testing.assert_close(value, actor.value_head(actor.trunk(latent)))
    torch.testing.assert_close(mean, actor.mlp(latent))


def test_one_trunk_pass_gives_the_two_pass_losses_and_gradients() -> None:
    obs, actions = _obs(6), torch.randn(6, 4, generator=torch.Generator().manual_seed(1))
    actor, critic = build_actor_critic(obs, GROUPS, 4, PolicyCfg(), torch.Generator().manual_seed(0))

    def loss_and_grads(fused: bool) -> tuple[torch.Tensor, list[torch.Tensor]]:
        actor.zero_grad()
        if fused:
            value = actor.update_distribution_and_value(obs)
        else:
            actor.update_distribution(obs)
            value = critic(obs)
        loss = actor.get_output_log_prob(actions).sum() + value.square().sum()
        loss.backward()
        return loss.detach(), [p.grad.clone() for p in actor.parameters()]

    (a, grads_a), (b, grads_b) = loss_and_grads(True), loss_and_grads(False)
    assert torch.equal(a, b)  # same forward arithmetic
    for ga, gb in zip(grads_a, grads_b, strict=True):
        torch.testing.assert_close(ga, gb)  # trunk gradients are summed in another order


def test_action_noise_comes_from_the_generator() -> None:
    obs = _obs(3)
    samples = []
    for _ in range(2):
        actor, _ = build_actor_critic(obs, GROUPS, 4, PolicyCfg(), torch.Generator().manual_seed(11))
        samples.append(actor(obs, stochastic_output=True))
    torch.manual_seed(999)  # the global RNG must not matter
    assert torch.equal(samples[0], samples[1])


def test_separate_critic_has_its_own_trunk() -> None:
    actor, critic = build_actor_critic(_obs(), GROUPS, 4, PolicyCfg(separate_critic=True),
                                       torch.Generator().manual_seed(0))
    assert isinstance(critic, TrunkModel) and actor.value_head is None
    actor_ids = {id(p) for p in actor.parameters()}
    assert not actor_ids & {id(p) for p in critic.parameters()}
    assert critic(_obs()).shape == (5, 1)


def test_a_bfloat16_trunk_computes_close_to_float32_and_keeps_float32_weights_and_outputs() -> None:
    """train_precision=bfloat16: the trunk's products in bfloat16 (8-bit mantissa: ~0.4 % per product),
    its outputs, the heads and every parameter float32, the state-dict keys those of float32."""
    obs = _obs(64)
    cfg = PolicyCfg(train_precision=Precision.BFLOAT16)
    exact, _ = build_actor_critic(obs, GROUPS, 4, PolicyCfg(), torch.Generator().manual_seed(0))
    fast, _ = build_actor_critic(obs, GROUPS, 4, cfg, torch.Generator().manual_seed(0))
    assert list(fast.state_dict()) == list(exact.state_dict())
    assert all(p.dtype == torch.float32 for p in fast.parameters())
    value = fast.update_distribution_and_value(obs)
    mean = fast.distribution.mean
    assert value.dtype == mean.dtype == torch.float32
    ref_value = exact.update_distribution_and_value(obs)
    torch.testing.assert_close(mean, exact.distribution.mean, atol=0.02, rtol=0.02)
    torch.testing.assert_close(value, ref_value, atol=0.02, rtol=0.02)
    assert not torch.equal(mean, exact.distribution.mean)  # bfloat16 did run
    # a model built for loading (eval, export) runs float32 whatever the config says
    loaded = TrunkModel(obs, GROUPS, "actor", 4, cfg, torch.Generator().manual_seed(0), stochastic=True,
                        value_head=True)
    loaded.load_state_dict(exact.state_dict())
    assert torch.equal(loaded(obs), exact(obs))
