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

The optimizer starts fresh (Adam at ``ppo.learning_rate``); the old value normalizer is kept.
"""

from __future__ import annotations

from pathlib import Path

import torch

from dronerace.cfg import clip
from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import check_finite_weights, load_checkpoint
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
        DroneraceError: ``old`` is not 2-D, a shared group changed its width, or an old group is missing
            in the new input.
    """
    if old.dim() != 2:
        raise DroneraceError(f"warm start: the old first layer has shape {tuple(old.shape)}, not (units, inputs)")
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


def warm_start(alg: RacingPPO, checkpoint: Path, obs_dims: dict[str, int], obs_groups: dict[str, list[str]],
               keep_std: bool = True) -> None:
    """Load the actor of ``checkpoint`` into ``alg``'s actor (and its value normalizer), widening the input
    and, where ``alg``'s trunk is wider, the layers (:func:`widen`).

    Args:
        alg: the new run's PPO (its actor of the same kind as the checkpoint's: ``separate_critic`` must match).
        checkpoint: a dronerace training checkpoint.
        obs_dims: group -> width of the new run.
        obs_groups: the new run's ``{"actor": [...], ...}``.
        keep_std: copy the old log-std too; False keeps the new actor's initial log-std.

    Raises:
        DroneraceError: unreadable checkpoint, fewer or more layers or a narrower one, incompatible groups,
            a damaged value normalizer,
            or NaN or inf in the loaded weights.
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
    if set(loaded) != set(new_state):
        raise DroneraceError(f"policy.warm_start: {checkpoint} has the layers {sorted(loaded)}, the new policy "
                             f"{sorted(new_state)} (policy.hidden_dims needs as many layers; separate_critic must match)")
    loaded[FIRST_LAYER] = first_layer_columns(loaded[FIRST_LAYER], old_groups, old_dims, obs_groups["actor"], obs_dims)
    actor.load_state_dict({key: widen(value, new_state[key], key, checkpoint) if value.shape != new_state[key].shape
                           else value for key, value in loaded.items()}, strict=True)
    if "value_normalizer_state_dict" in state:
        try:  # a hand-edited or damaged file: not a state dict, or one of another shape
            alg.value_normalizer.load_state_dict(state["value_normalizer_state_dict"])
        except (TypeError, RuntimeError, ValueError, KeyError, AttributeError) as exc:
            first = str(exc).splitlines()[0] if str(exc) else ""
            raise DroneraceError(f"policy.warm_start: {clip(str(checkpoint))}: its value normalizer is damaged "
                                 f"({type(exc).__name__}: {clip(first, 200)})") from None
    for module in (actor, alg.value_normalizer):  # before the new run saves its first checkpoint
        check_finite_weights(module, f"policy.warm_start: {checkpoint}")
