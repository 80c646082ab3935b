"""Deterministic policy from a training checkpoint, for evaluation and deployment."""

from __future__ import annotations

from pathlib import Path

import torch
from tensordict import TensorDict
from torch import Tensor, nn

from dronerace.cfg import clip, update
from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import load_checkpoint
from dronerace.learn.config import PolicyCfg
from dronerace.learn.depth_features import FlatDepth
from dronerace.learn.encoded_env import DEPTH, LATENT, latent_of
from dronerace.learn.encoder import VAE
from dronerace.learn.models import TrunkModel
from dronerace.learn.runner import ACTOR_GROUPS
from dronerace.sim.device import resolve_device

_ENCODER_BATCH = 4096
"""Images per DCE forward pass at evaluation."""

NETWORK_FIELDS = ("hidden_dims", "activation", "init_log_std", "separate_critic")
"""The fields of a checkpoint's ``config.policy`` that build its actor. The others say how its run
began (``warm_start``, or an option retired since: experiments/two_process/stage4opt.pt holds
``warm_start_optimizer: true``); the trained weights do not depend on them to fly."""


class Policy(nn.Module):
    """obs TensorDict -> (N, 4) mean action (AETR in [-1, 1] after the env's clip); DCE latent = mean,
    or the flat nearness map of the depth image."""

    def __init__(self, actor: TrunkModel, encoder: nn.Module | None, groups: list[str]) -> None:
        super().__init__()
        self.actor = actor.eval()
        self.encoder = encoder.eval() if encoder is not None else None
        self.groups = groups

    @torch.no_grad()
    def forward(self, obs: TensorDict) -> Tensor:
        """Args:
            obs: groups ``state`` (N, 18), ``waypoints`` (N, 34), ``last_action`` (N, 4) and, for a
                camera policy, ``depth`` (N, 1, H, W) normalized depth.

        Returns:
            (N, 4) actions, the mean of the action distribution.
        """
        missing = [g for g in self.groups if g != LATENT and g not in obs]
        if self.encoder is not None and DEPTH not in obs:
            missing.append(DEPTH)
        if missing:
            raise DroneraceError(f"policy needs observation groups {missing}; got {sorted(obs.keys())}")
        groups = {g: obs[g] for g in self.groups if g != LATENT}
        if self.encoder is not None:
            groups[LATENT] = latent_of(self.encoder, obs[DEPTH], sample=False, generator=None,
                                       batch_size=_ENCODER_BATCH)
        return self.actor(TensorDict(groups, batch_size=obs.batch_size))


def load_policy(checkpoint: str | Path, device: str | torch.device = "cpu") -> Policy:
    """The trained policy of a checkpoint file (or of a run directory's newest checkpoint).

    Returns a callable ``policy(obs TensorDict) -> (N, 4) actions``: the mean action, computed
    from the DCE latent *mean* (the paper samples the latent in training; we evaluate with the mean).
    """
    device = resolve_device(device)
    return policy_from_state(load_checkpoint(Path(checkpoint), device), str(checkpoint), device)


def policy_from_state(state: dict, source: str, device: str | torch.device = "cpu") -> Policy:
    """:func:`load_policy` of an already loaded checkpoint (``source`` names it in errors)."""
    saved = state["config"]["policy"]
    cfg = update(PolicyCfg(), {k: saved[k] for k in NETWORK_FIELDS if k in saved} if isinstance(saved, dict) else saved,
                 source)
    dims: dict[str, int] = state["obs_dims"]
    groups = [g for g in ACTOR_GROUPS if g in dims]
    try:  # a hand-edited or damaged checkpoint: weights that do not fit the sizes it declares
        dummy = TensorDict({g: torch.zeros(1, dims[g]) for g in groups}, batch_size=[1])
        generator = torch.Generator().manual_seed(0)  # only initializes weights that the state dict overwrites
        actor = TrunkModel(dummy, {"actor": groups}, "actor", int(state["actor_state_dict"]["mlp.1.bias"].numel()),
                           cfg, generator, stochastic=True, value_head=not cfg.separate_critic)
        actor.load_state_dict(state["actor_state_dict"], strict=True)
        encoder = None
        if "depth_features" in state:
            encoder = FlatDepth.from_spec(state["depth_features"])
        elif "encoder_state_dict" in state:
            encoder = VAE(*state["encoder_resolution"]).encoder
            encoder.load_state_dict(state["encoder_state_dict"], strict=True)
    except (RuntimeError, KeyError, TypeError, ValueError, IndexError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else ""
        raise DroneraceError(f"{source}: the policy's weights do not match the sizes and config saved with them "
                             f"({type(exc).__name__}: {clip(first, 200)})") from None
    return Policy(actor, encoder, groups).to(resolve_device(device))
