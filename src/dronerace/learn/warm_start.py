"""Start a new run from a trained policy whose input lacks some groups, or whose trunk is narrower
(``policy.warm_start``).

The shipped state policy already races through gates; a depth policy that starts from it only
has to learn what the new input (the depth features) adds. Every actor tensor of equal shape is
copied; the first layer's weight is rebuilt column block by column block: a group the old
policy read keeps its columns, a new group's columns are zero. With zero columns the new
network computes exactly the old function at the start, whatever the new input holds.

A wider trunk (``policy.hidden_dims`` at least the old widths, layer by layer, same depth) is
grown the same way: the old units come first, each new unit keeps its fresh initialization for
its input weights and bias, and every weight *from* a new unit to an old unit or head starts at
zero, so the new units change nothing until training moves those weights.

A run with a separate critic that starts from a shared-trunk checkpoint gets the old trunk and
value head as its critic (columns matched by group the same way, so a privileged group the critic
alone reads starts at zero): its first values are exactly the old ones.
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


def widen(old: torch.Tensor, fresh: torch.Tensor, key: str, source: Path) -> torch.Tensor:
    """``old`` embedded in the first rows and columns of ``fresh`` (a wider layer's initial tensor).

    Args:
        old: (O, I) weight or (O,) bias of the old actor.
        fresh: the new actor's initial tensor, (O', I') with O' >= O and I' >= I, or (O',).
        key: state-dict key (for the message).
        source: the old checkpoint (for the message).

    Returns:
        ``fresh`` with ``old`` in its top-left block and zeros in the rest of the old rows (the
        weights from new input units to old units); the new rows keep their initialization.

    Raises:
        DroneraceError: other rank, or a narrower dimension.
    """
    if old.dim() != fresh.dim() or any(o > f for o, f in zip(old.shape, fresh.shape)):
        raise DroneraceError(f"policy.warm_start: {source}: {key} has shape {tuple(old.shape)}, the new policy "
                             f"{tuple(fresh.shape)}: policy.hidden_dims may only widen the old layers "
                             f"(same number of layers, each at least as wide) and separate_critic must match")
    out = fresh.clone()
    rows = old.shape[0]
    if old.dim() == 1:
        out[:rows] = old
    else:
        out[:rows] = 0.0
        out[:rows, :old.shape[1]] = old
    return out


STD_PARAM = "distribution.log_std_param"
"""State-dict key of the actor's state-independent log-std (rsl_rl GaussianDistribution, std_type log)."""

VALUE_HEAD = "value_head."
"""State-dict prefix of a shared-trunk actor's value head; a separate critic's head is ``mlp.1``."""


def check_layers(loaded: dict[str, torch.Tensor], new_state: dict[str, torch.Tensor], checkpoint: Path,
                 what: str) -> None:
    """Raise unless ``loaded`` (the old ``what`` network) has the same layers as ``new_state``.

    Raises:
        DroneraceError: other layers (another depth, or a value head on one side only).
    """
    if set(loaded) != set(new_state):
        raise DroneraceError(f"policy.warm_start: {checkpoint} has the {what} layers {sorted(loaded)}, the new "
                             f"policy {sorted(new_state)} (policy.hidden_dims needs as many layers; separate_critic "
                             f"must match, unless the checkpoint shares its trunk and the new critic is separate)")


def widened(loaded: dict[str, torch.Tensor], new_state: dict[str, torch.Tensor],
            checkpoint: Path) -> dict[str, torch.Tensor]:
    """``loaded`` (layers as :func:`check_layers` checked) with every tensor whose shape differs from
    its ``new_state`` counterpart :func:`widen`-ed into it."""
    return {key: widen(value, new_state[key], key, checkpoint) if value.shape != new_state[key].shape else value
            for key, value in loaded.items()}


def critic_from_value_path(actor_state: dict[str, torch.Tensor], old_groups: list[str], old_dims: dict[str, int],
                           critic: torch.nn.Module, critic_groups: list[str], dims: dict[str, int],
                           checkpoint: Path) -> None:
    """Load a shared-trunk actor's trunk and value head into a separate ``critic`` (widened where wider).

    Args:
        actor_state: the old actor's state dict (trunk ``mlp.0``, value head ``value_head``).
        old_groups, old_dims: the old input groups (concatenation order) and widths.
        critic: the new critic, a :class:`~dronerace.learn.models.TrunkModel` with a 1-d head.
        critic_groups, dims: its input groups and every group's width in the new run.
        checkpoint: the old checkpoint (for messages).
    """
    loaded = {k: v for k, v in actor_state.items() if k.startswith("mlp.0.")}
    loaded |= {"mlp.1." + k[len(VALUE_HEAD):]: v for k, v in actor_state.items() if k.startswith(VALUE_HEAD)}
    loaded[FIRST_LAYER] = first_layer_columns(loaded[FIRST_LAYER], old_groups, old_dims, critic_groups, dims)
    new_state = critic.state_dict()
    check_layers(loaded, new_state, checkpoint, "critic")
    critic.load_state_dict(widened(loaded, new_state, checkpoint), strict=True)


def warm_start(alg: RacingPPO, checkpoint: Path, obs_dims: dict[str, int], obs_groups: dict[str, list[str]],
               keep_std: bool = True, keep_optimizer: bool = False) -> None:
    """Load the actor of ``checkpoint`` into ``alg``'s actor (and its value normalizer), widening the input
    and, where ``alg``'s trunk is wider, the layers (:func:`widen`).

    Args:
        alg: the new run's PPO (shared-trunk actor-critic, or a separate critic: see the module docstring).
        checkpoint: a dronerace training checkpoint.
        obs_dims: group -> width of the new run, every group its actor or critic reads.
        obs_groups: the new run's ``{"actor": [...], ...}``.
        keep_std: copy the old log-std too; False keeps the new actor's initial log-std.
        keep_optimizer: also load the old run's optimizer state and adaptive learning rate; the
            input must not widen (new columns have no moments).

    Raises:
        DroneraceError: unreadable checkpoint, fewer or more layers or a narrower one, incompatible
            groups, or ``keep_optimizer`` with a widened input or trunk.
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
    split = any(k.startswith(VALUE_HEAD) for k in loaded) and not any(k.startswith(VALUE_HEAD) for k in new_state)
    if split:  # shared trunk -> separate critic: the old value path becomes the critic
        if keep_optimizer:
            raise DroneraceError(f"policy.warm_start_optimizer: {checkpoint} shares its trunk with the critic, the "
                                 "new policy has a separate critic: the optimizer state fits the same networks only")
        critic_from_value_path(loaded, old_groups, old_dims, alg.critic, obs_groups["critic"], obs_dims, checkpoint)
        loaded = {k: v for k, v in loaded.items() if not k.startswith(VALUE_HEAD)}
    loaded[FIRST_LAYER] = first_layer_columns(loaded[FIRST_LAYER], old_groups, old_dims, obs_groups["actor"], obs_dims)
    check_layers(loaded, new_state, checkpoint, "actor")
    grown = [key for key, value in loaded.items() if value.shape != new_state[key].shape]
    if keep_optimizer and grown:
        raise DroneraceError(f"policy.warm_start_optimizer: {checkpoint}'s trunk is narrower than policy.hidden_dims "
                             f"({grown[0]}): the optimizer state fits the same widths only")
    actor.load_state_dict(widened(loaded, new_state, checkpoint), strict=True)
    if "value_normalizer_state_dict" in state:
        alg.value_normalizer.load_state_dict(state["value_normalizer_state_dict"])
    if keep_optimizer:
        alg.optimizer.load_state_dict(state["optimizer_state_dict"])
        alg.set_learning_rate(state["learning_rate"])
