"""Which policy flies: the policy contract, the loader of a ``--policy`` string, its checks.

The contract (``dronerace.env.rollout.Policy``, the one policy interface of the evaluation, of
``dronerace fly`` and of the scripted pilot). A policy is a callable ``policy(obs) -> actions``:

* ``obs``: a :class:`tensordict.TensorDict` of batch size ``[N]`` holding the env's observation
  groups: ``policy`` (N, 56) = ``state`` (N, 18) + ``waypoints`` (N, 34) + ``last_action``
  (N, 4) concatenated, the three parts also as their own groups, and, with the camera on,
  ``depth`` (N, 1, H, W) normalized depth (see ``dronerace.env.observations`` and docs/env.md).
* ``actions``: a (N, 4) float tensor on the obs device, AETR (aileron = roll rate, elevator =
  pitch rate, throttle, rudder = yaw rate, Betaflight/FRD convention) in [-1, 1]; values outside
  are clipped, as rl_games does.
* optional attribute ``obs_dims``: group name -> per-env shape (e.g. ``{"state": (18,)}``)
  the policy was built for; when present it is checked against the env before the first step.

Policy strings: ``shipped`` (the default: the project's shipped policy, a training checkpoint that
ships inside the package as ``dronerace/data/policies/shipped.pt``, found through the installed
package and never through the working directory: ``dronerace.learn.shipped``), ``shipped:STAGE``
(a stage of the shipped chain, e.g. ``shipped:depth_structured``, as ``policy.warm_start`` names it),
``scripted`` (the env's pursuit pilot, ``dronerace.env.scripted.ScriptedPolicy``), a training
checkpoint ``.pt`` (``dronerace.learn.policy.load_policy``: mean action, DCE latent mean; the env
is built from the checkpoint's own env config), a TorchScript ``.pt`` exported from the flat
``policy`` group ((N, 56) -> (N, 4)), or ``package.module:function`` (a module named ``shipped``
is not reachable so: ``shipped:NAME`` always names a stage).

A policy keeps no per-episode state (a recurrent one would need the env's reset signal, which
this contract does not carry).
"""

from __future__ import annotations

import difflib
import importlib
import warnings
import zipfile
from pathlib import Path

import torch
from torch import Tensor

from dronerace.cfg import show
from dronerace.env.rollout import Policy
from dronerace.env.scripted import SCRIPTED, ScriptedPolicy
from dronerace.errors import DroneraceError
from dronerace.learn.checkpoint import check_finite_weights
from dronerace.learn.shipped import SHIPPED, shipped_checkpoint, shipped_names, shipped_path  # noqa: F401 (shipped_path: re-exported)

NAMES = (*shipped_names(), SCRIPTED)
"""The policy strings that are names, not paths."""


def default_policy() -> str:
    """The policy ``dronerace eval`` flies without ``--policy``: ``shipped``."""
    return SHIPPED


def policy_file(spec: str) -> Path | None:
    """The file a policy string names: the package's checkpoint for ``shipped`` and ``shipped:STAGE``,
    the path itself for a ``.pt`` / ``.pth`` path; None for ``scripted`` and ``module:function``.

    Raises:
        DroneraceError: the file is missing, an unknown ``shipped:`` stage (the message lists the
            shipped names), or ``spec`` is no policy string at all (an unknown name).
    """
    shipped = shipped_checkpoint(spec)
    if shipped is not None:
        return shipped
    if spec.endswith((".pt", ".pth")):
        path = Path(spec)
        if not path.is_file():
            raise DroneraceError(f"policy checkpoint {spec} not found")
        return path
    if spec == SCRIPTED or ":" in spec:
        return None
    close = difflib.get_close_matches(spec, NAMES, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise DroneraceError(f"unknown policy {show(spec, 60)}{hint}: give 'shipped', 'scripted', a checkpoint "
                         "or TorchScript path (.pt) or 'package.module:function'")


def policy_label(spec: str) -> str:
    """A short name of a policy string for tables and titles."""
    return Path(spec).name if spec.endswith((".pt", ".pth", ".onnx")) else spec


def resolve_policy(spec: str, env, device: str) -> Policy:
    """The callable a ``--policy`` string names, bound to ``env`` where it needs the env.

    Args:
        spec: ``shipped`` or ``shipped:STAGE`` (a checkpoint in the package); ``scripted``; a
            checkpoint or TorchScript path (``.pt``, ``.pth``); or ``package.module:function`` naming a callable
            that follows the contract.
        env: the :class:`~dronerace.env.RacingEnv` it will fly (the scripted baseline reads the
            track from it).
        device: torch device of the env.

    Raises:
        DroneraceError: unknown policy name, missing checkpoint, unknown module or attribute, or
            not a callable.
    """
    if spec == SCRIPTED:
        return ScriptedPolicy(env)
    path = policy_file(spec)
    if path is not None:
        return _load_file(path, device)
    return _import_callable(spec)


def checkpoint_env_cfg(spec: str):
    """The env config a training checkpoint (a shipped name or a path) was trained with, or None for any
    other policy."""
    from dronerace.learn.checkpoint import checkpoint_env

    path = policy_file(spec)
    state = _training_state(path) if path is not None else None
    return None if state is None else checkpoint_env(state, str(path))


def check_policy(policy: Policy, obs, num_envs: int) -> None:
    """Fail with a clear message if ``policy`` cannot fly on ``obs`` (the env's first observation).

    Compares the policy's ``obs_dims`` (if it has one) with the env's groups, then calls it once
    and checks the action shape and dtype.

    Raises:
        DroneraceError: wrong observation size, failing call, or wrong action shape.
    """
    env_dims = {k: tuple(v.shape[1:]) for k, v in obs.items()}
    wanted = getattr(policy, "obs_dims", None)
    if wanted is not None:
        for group, dims in dict(wanted).items():
            if group not in env_dims:
                raise DroneraceError(f"policy needs observation group {group!r}, which the env does "
                                     f"not produce (env groups: {_fmt_dims(env_dims)}); check the "
                                     "camera / obs settings the policy was trained with")
            if tuple(dims) != env_dims[group]:
                raise DroneraceError(f"policy expects observation {group!r} of size {tuple(dims)}, the "
                                     f"env gives {env_dims[group]} (env groups: {_fmt_dims(env_dims)})")
    try:
        with torch.inference_mode():
            actions = policy(obs)
    except (RuntimeError, KeyError, ValueError, TypeError, IndexError) as exc:
        raise DroneraceError(f"policy failed on the env's observation ({_fmt_dims(env_dims)}): "
                             f"{type(exc).__name__}: {exc}") from None
    if not isinstance(actions, Tensor) or tuple(actions.shape) != (num_envs, 4):
        got = tuple(actions.shape) if isinstance(actions, Tensor) else type(actions).__name__
        raise DroneraceError(f"policy must return a ({num_envs}, 4) AETR tensor, got {got}")
    if not actions.is_floating_point():
        raise DroneraceError(f"policy must return float actions, got {actions.dtype}")


def _training_state(path: Path) -> dict | None:
    """The contents of a dronerace training checkpoint; None if ``path`` may be a TorchScript policy
    (a zip archive that is no training checkpoint).

    Raises:
        DroneraceError: the file is missing; or ``load_checkpoint``'s diagnosis of a file that cannot
            be TorchScript either: an unsafe pickle (Python objects beyond tensors and plain
            containers), a damaged training checkpoint, a file that is no zip archive (a raw pickle,
            a truncated file).
    """
    from dronerace.learn.checkpoint import load_checkpoint

    if not path.is_file():
        raise DroneraceError(f"policy checkpoint {path} not found")
    try:
        with warnings.catch_warnings():  # torch.load notes a TorchScript archive; we load those next
            warnings.simplefilter("ignore", UserWarning)
            return load_checkpoint(path)
    except DroneraceError as exc:  # load_checkpoint's wording of an unsafe pickle and of a damaged checkpoint
        if "unsafe checkpoint" in str(exc) or "a damaged one" in str(exc) or not zipfile.is_zipfile(path):
            raise
        return None


def _load_file(path: Path, device: str) -> Policy:
    """A training checkpoint (with its observation sizes) or a TorchScript module of the flat obs."""
    state = _training_state(path)
    if state is not None:
        from dronerace.learn.encoded_env import feature_resolution
        from dronerace.learn.policy import policy_from_state

        policy = policy_from_state(state, str(path), device)
        check_finite_weights(policy, str(path))
        dims = state["obs_dims"]
        policy.obs_dims = {g: (dims[g],) for g in policy.groups if g in dims and g != "latent"}
        if policy.encoder is not None:
            policy.obs_dims["depth"] = (1, *feature_resolution(policy.encoder))
        return policy
    try:
        module = torch.jit.load(str(path), map_location=device)
    except (RuntimeError, ValueError) as exc:
        raise DroneraceError(f"{path}: neither a dronerace training checkpoint nor a TorchScript "
                             f"policy ({type(exc).__name__}: {exc})") from None
    check_finite_weights(module, str(path))
    return _FlatPolicy(module.eval())


class _FlatPolicy:
    """An exported (TorchScript) policy of the flat ``policy`` group: (N, 56) -> (N, 4)."""

    def __init__(self, module: torch.nn.Module) -> None:
        self.module = module

    def __call__(self, obs) -> Tensor:
        return self.module(obs["policy"])


def _import_callable(spec: str) -> Policy:
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise DroneraceError(f"policy {show(spec, 60)}: cannot import module {show(module_name, 60)} ({exc})") from None
    fn = getattr(module, attr, None)
    if fn is None:
        raise DroneraceError(f"policy {show(spec, 60)}: module {show(module_name, 60)} has no attribute {show(attr, 60)}")
    if not callable(fn):
        raise DroneraceError(f"policy {show(spec, 60)}: {show(attr, 60)} is not callable")
    return fn


def _fmt_dims(dims: dict[str, tuple]) -> str:
    return ", ".join(f"{k} {v}" for k, v in dims.items())
