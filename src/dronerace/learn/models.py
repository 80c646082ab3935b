"""Actor-critic models in rsl_rl 5.5.1's model protocol (reference §12.2).

rsl_rl builds an actor and a critic as two models and optimizes ``chain(actor.parameters(),
critic.parameters())``; it has no shared trunk. Here the actor (:class:`TrunkModel`) owns the
trunk, the mean head, the state-independent log-std and, when shared, the value head;
:class:`SharedValueModel` is the critic as a *view* of that actor (it registers no parameters),
so every parameter is optimized and gradient-clipped exactly once, as in rl_games
(``separate: False``). With ``separate_critic`` the critic is a second :class:`TrunkModel`.
"""

from __future__ import annotations

import math

import torch
from rsl_rl.models import MLPModel
from rsl_rl.modules.distribution import GaussianDistribution
from tensordict import TensorDict
from torch import Tensor, nn

from dronerace.learn.config import Activation, PolicyCfg, Precision

_ACTIVATIONS = {Activation.ELU: nn.ELU, Activation.RELU: nn.ReLU, Activation.TANH: nn.Tanh}


class SeededGaussian(GaussianDistribution):
    """rsl_rl's Gaussian with a state-independent log-std, sampling from an explicit generator."""

    def __init__(self, output_dim: int, init_log_std: float, generator: torch.Generator) -> None:
        super().__init__(output_dim, init_std=math.exp(init_log_std), std_type="log")
        self.generator = generator

    def sample(self) -> Tensor:
        """(B, A) action sample, mean + std * eps with eps drawn from ``self.generator``."""
        mean, std = self.mean, self.std
        eps = torch.randn(mean.shape, generator=self.generator, device=mean.device, dtype=mean.dtype)
        return mean + std * eps


class Trunk(nn.Sequential):
    """The hidden layers (Linear + activation each), optionally under bfloat16 autocast.

    ``compute_dtype`` None runs float32; torch.bfloat16 runs the layers' products in bfloat16 and
    returns float32 features, so the heads, the distribution and the losses stay float32. The
    state-dict keys are those of a plain Sequential (checkpoints do not record the format).
    """

    def __init__(self, *layers: nn.Module, compute_dtype: torch.dtype | None = None) -> None:
        super().__init__(*layers)
        self.compute_dtype = compute_dtype

    def forward(self, x: Tensor) -> Tensor:
        """(B, I) inputs -> (B, H) float32 features."""
        if self.compute_dtype is None:
            return super().forward(x)
        with torch.autocast(x.device.type, dtype=self.compute_dtype):
            return super().forward(x).float()


class TrunkModel(MLPModel):
    """Concatenated 1-D observation groups -> trunk (Linear + activation per layer) -> linear head.

    Reuses MLPModel's forward / distribution / normalization plumbing; ``mlp`` is
    ``Sequential(trunk, head)``. Input normalization is off, as in the original (normalize_input False).
    """

    def __init__(self, obs: TensorDict, obs_groups: dict[str, list[str]], obs_set: str, output_dim: int,
                 cfg: PolicyCfg, generator: torch.Generator, stochastic: bool, value_head: bool,
                 train: bool = False) -> None:
        """``train``: the trunk computes in ``cfg.train_precision`` (a loaded policy is built with False:
        float32)."""
        nn.Module.__init__(self)
        self.obs_groups, self.obs_dim = self._get_obs_dim(obs, obs_groups, obs_set)
        self.obs_normalization = False
        self.obs_normalizer = nn.Identity()
        self.distribution = SeededGaussian(output_dim, cfg.init_log_std, generator) if stochastic else None
        layers: list[nn.Module] = []
        width = self.obs_dim
        for hidden in cfg.hidden_dims:
            layers += [nn.Linear(width, hidden), _ACTIVATIONS[cfg.activation]()]
            width = hidden
        bf16 = train and cfg.train_precision is Precision.BFLOAT16
        self.mlp = nn.Sequential(Trunk(*layers, compute_dtype=torch.bfloat16 if bf16 else None),
                                 nn.Linear(width, output_dim))
        self.value_head = nn.Linear(width, 1) if value_head else None
        init_parameters(self, generator)

    @property
    def trunk(self) -> nn.Module:
        """The hidden layers shared by the heads."""
        return self.mlp[0]

    def update_distribution(self, obs: TensorDict) -> None:
        """Set the action distribution for ``obs`` without sampling (PPO's update needs only its log-probs)."""
        self.distribution.update(self.mlp(self.get_latent(obs)))

    def value(self, obs: TensorDict) -> Tensor:
        """(B, 1) value from the shared trunk; only when built with ``value_head``."""
        return self.value_head(self.trunk(self.get_latent(obs)))

    def update_distribution_and_value(self, obs: TensorDict) -> Tensor:
        """:meth:`update_distribution` and :meth:`value` from one trunk pass; returns the (B, 1) value.

        PPO's update needs both for every minibatch; one pass halves the trunk's forward and
        backward work (the trunk gradient is the sum of both heads' contributions either way).
        """
        features = self.trunk(self.get_latent(obs))
        self.distribution.update(self.mlp[1](features))
        return self.value_head(features)


class SharedValueModel(nn.Module):
    """The critic of a shared-trunk actor: calls ``actor.value``; owns no parameters."""

    is_recurrent: bool = False

    def __init__(self, actor: TrunkModel) -> None:
        super().__init__()
        object.__setattr__(self, "_actor", actor)  # not a submodule: its parameters belong to the actor

    def forward(self, obs: TensorDict, masks: Tensor | None = None, hidden_state: None = None) -> Tensor:
        """(B, 1) value."""
        return self._actor.value(obs)

    def get_hidden_state(self) -> None:
        return None

    def reset(self, dones: Tensor | None = None, hidden_state: None = None) -> None:
        """No recurrent state."""

    def update_normalization(self, obs: TensorDict) -> None:
        """No input normalization."""


def build_actor_critic(obs: TensorDict, obs_groups: dict[str, list[str]], num_actions: int, cfg: PolicyCfg,
                       generator: torch.Generator) -> tuple[TrunkModel, nn.Module]:
    """The actor and the critic for PPO.

    Args:
        obs: one observation TensorDict (shapes only are used).
        obs_groups: ``{"actor": [...], "critic": [...]}`` group names, in concatenation order.
        num_actions: A.
        cfg: network settings.
        generator: draws the initial weights and, later, the action noise.
    """
    shared = not cfg.separate_critic
    actor = TrunkModel(obs, obs_groups, "actor", num_actions, cfg, generator, stochastic=True, value_head=shared,
                       train=True)
    if shared:
        return actor, SharedValueModel(actor)
    return actor, TrunkModel(obs, obs_groups, "critic", 1, cfg, generator, stochastic=False, value_head=False,
                             train=True)


def init_parameters(module: nn.Module, generator: torch.Generator) -> None:
    """PyTorch's default init of every Linear / Conv / ConvTranspose layer, drawn from ``generator``.

    weight ~ kaiming_uniform(a=sqrt(5)), bias ~ U(-1/sqrt(fan_in), 1/sqrt(fan_in)), as
    ``reset_parameters`` does with the global RNG.
    """
    with torch.no_grad():
        for layer in module.modules():
            if isinstance(layer, (nn.Linear, nn.Conv2d, nn.ConvTranspose2d)):
                nn.init.kaiming_uniform_(layer.weight, a=math.sqrt(5), generator=generator)
                if layer.bias is not None:
                    fan_in, _ = nn.init._calculate_fan_in_and_fan_out(layer.weight)
                    bound = 1.0 / math.sqrt(fan_in) if fan_in > 0 else 0.0
                    nn.init.uniform_(layer.bias, -bound, bound, generator=generator)
