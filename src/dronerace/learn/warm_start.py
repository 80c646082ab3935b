"""Start a new run from a trained policy whose input lacks some groups (``policy.warm_start``).

The shipped state policy already races through gates; a depth policy that starts from it only
has to learn what the new input (the depth features) adds. Every actor tensor of equal shape is
copied; the first layer's weight is rebuilt column block by column block: a group the old
policy read keeps its columns, a new group's columns are zero. With zero columns the new
network computes exactly the old function at the start, whatever the new input holds.
"""

from __future__ import annotations

from pathlib import Path

import torch

from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import load_checkpoint
from dronerace.learn.ppo import RacingPPO
from dronerace.learn.runner import ACTOR_GROUPS

FIRST_LAYER = "mlp.0.0.weight"
"""State-dict key of the actor's first Linear weight, (hidden, obs_dim)."""


def first_layer_columns(old: torch.Tensor, old_groups: list[str], old_dims: dict[str, int], new_groups: list[str],
                        new_dims: dict[str, int]) -> torch.Tensor:
    """The new first-layer weight (H, sum of new dims): old columns per shared group, zeros for new groups.

    Args:
        old: (H, sum of old dims) weight; its columns follow ``old_groups`` in order.
        old_groups, new_groups: group names in concatenation order.
        old_dims, new_dims: group -> width.

    Raises:
        DroneraceError: a shared group changed its width, or an old group is missing in the new input.
    """
    offsets, start = {}, 0
    for g in old_groups:
        offsets[g] = start
        start += old_dims[g]
    if start != old.shape[1]:
        raise DroneraceError(f"warm start: the old first layer has {old.shape[1]} inputs, its groups {start}")
    missing = [g for g in old_groups if g not in new_groups]
    if missing:
        raise DroneraceError(f"warm start: the new policy does not read the old policy's groups {missing}")
    blocks = []
    for g in new_groups:
        if g in offsets:
            if old_dims[g] != new_dims[g]:
                raise DroneraceError(f"warm start: group {g!r} has width {old_dims[g]} in the old policy, "
                                     f"{new_dims[g]} in the new one")
            blocks.append(old[:, offsets[g]:offsets[g] + old_dims[g]])
        else:
            blocks.append(old.new_zeros(old.shape[0], new_dims[g]))
    return torch.cat(blocks, dim=1)


STD_PARAM = "distribution.log_std_param"
"""State-dict key of the actor's state-independent log-std (rsl_rl GaussianDistribution, std_type log)."""


def warm_start(alg: RacingPPO, checkpoint: Path, obs_dims: dict[str, int], obs_groups: dict[str, list[str]],
               keep_std: bool = True, keep_optimizer: bool = False) -> None:
    """Load the actor of ``checkpoint`` into ``alg``'s actor (and its value normalizer), widening the input.

    Args:
        alg: the new run's PPO (shared-trunk actor-critic).
        checkpoint: a dronerace training checkpoint.
        obs_dims: group -> width of the new run.
        obs_groups: the new run's ``{"actor": [...], ...}``.
        keep_std: copy the old log-std too; False keeps the new actor's initial log-std.
        keep_optimizer: also load the old run's optimizer state and adaptive learning rate; the
            input must not widen (new columns have no moments).

    Raises:
        DroneraceError: unreadable checkpoint, other hidden widths, incompatible groups, or
            ``keep_optimizer`` with a widened input.
    """
    if not checkpoint.is_file():
        raise DroneraceError(f"policy.warm_start: {checkpoint} not found")
    state = load_checkpoint(checkpoint)
    old_dims: dict[str, int] = state["obs_dims"]
    old_groups = [g for g in ACTOR_GROUPS if g in old_dims]
    actor = alg.actor
    new_state = actor.state_dict()
    loaded = dict(state["actor_state_dict"])
    if not keep_std:
        loaded[STD_PARAM] = new_state[STD_PARAM]
    if keep_optimizer and (old_groups != obs_groups["actor"] or any(old_dims[g] != obs_dims[g] for g in old_groups)):
        raise DroneraceError(f"policy.warm_start_optimizer: {checkpoint} reads the groups {old_groups}, the new "
                             f"policy {obs_groups['actor']} (or other widths): the optimizer state fits the same input only")
    loaded[FIRST_LAYER] = first_layer_columns(loaded[FIRST_LAYER], old_groups, old_dims, obs_groups["actor"], obs_dims)
    for key, value in loaded.items():
        if key not in new_state or new_state[key].shape != value.shape:
            got = tuple(new_state[key].shape) if key in new_state else "missing"
            raise DroneraceError(f"policy.warm_start: {checkpoint}: {key} has shape {tuple(value.shape)}, the new "
                                 f"policy {got} (policy.hidden_dims and separate_critic must match)")
    actor.load_state_dict(loaded, strict=True)
    if "value_normalizer_state_dict" in state:
        alg.value_normalizer.load_state_dict(state["value_normalizer_state_dict"])
    if keep_optimizer:
        alg.optimizer.load_state_dict(state["optimizer_state_dict"])
        alg.set_learning_rate(state["learning_rate"])
