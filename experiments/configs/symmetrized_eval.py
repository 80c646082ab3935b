# Needs the code at commit d7b7d38b6219 to run (`git checkout d7b7d38b6219`): dronerace.learn.symmetry is gone.
# (It was scripts/symmetrized_eval.py.)
"""Diagnostic (docs/recipes.md, *A heavier crash penalty, and a symmetrized or one-sided policy at deploy time*):
evaluate a flat-depth training checkpoint made left-right symmetric, or one-sided, at deploy time.

    .venv/bin/python scripts/symmetrized_eval.py sym|mirror|left|right SUITE CHECKPOINT OUT_DIR [--mirror]

``sym`` flies pi(o) = (f(o) + A f(M o)) / 2, with M the mirror of the observation groups (the
depth image flipped left-right) and A that of the action (``dronerace.learn.symmetry``); ``mirror``
flies A f(M o) alone, which on the mirrored tracks (``--mirror``) is f's own flight mirrored up to
float rounding (a check of the maps). ``left`` (``right``) shows f every segment's turn as a left
(right) one: f(o) where the gate after the next lies left (right) of the next, A f(M o) where it
does not, decided once per segment (:class:`Canonical`). Everything else is ``dronerace eval``'s:
the checkpoint's env, the suite's seeds, the run directory. It wraps the evaluator's policy
loader, so it is a script for this one measurement, not a CLI option.
"""

from __future__ import annotations

import argparse
import sys

import torch
from tensordict import TensorDict
from torch import Tensor

import dronerace.evaluate.rollout as rollout
from dronerace.app.evaluate import evaluate
from dronerace.env.observations import NUM_OBS_WAYPOINTS, WAYPOINT_DIM
from dronerace.errors import DroneraceError
from dronerace.learn.symmetry import ObservationMirror


def _observation_mirror() -> ObservationMirror:
    """M of the state, waypoints and last_action groups; the raw depth image is flipped apart."""
    return ObservationMirror(["state", "waypoints", "last_action"], depth_resolution=None)


def _mirrored(mirror: ObservationMirror, obs: TensorDict) -> TensorDict:
    mirrored = mirror.observations(obs)
    mirrored["depth"] = obs["depth"].flip(-1)  # the raw (N, 1, H, W) image: columns reversed
    return mirrored


def gate_centres(waypoints: Tensor) -> Tensor:
    """waypoints: (N, 34) observation group -> (N, 2, 3) the next two gates' centres, body frame
    (FLU), in units of the corner distance scale (20 m; distances clamped at 1)."""
    block = waypoints.view(-1, NUM_OBS_WAYPOINTS, WAYPOINT_DIM)  # [cosine, 4 distances, 4 x 3 unit vectors]
    dist, unit = block[..., 1:5], block[..., 5:17].reshape(-1, NUM_OBS_WAYPOINTS, 4, 3)
    return (dist.unsqueeze(-1) * unit).mean(2)


class Canonical:
    """f with every segment's turn shown as one side's: mirrored where the gate after the next lies
    on the other side (body y, FLU) of the next gate. The side is latched per env when a segment
    starts, i.e. when the new next gate is nearer the last step's second gate than its first (a
    gate passed, or a reset), so that it does not flip within a segment."""

    def __init__(self, policy, left: bool) -> None:
        self.policy, self.left = policy, left
        self.obs_dims = getattr(policy, "obs_dims", None)
        self.mirror = _observation_mirror()
        self.last: Tensor | None = None  # (N, 2, 3) the last step's gate centres
        self.flip: Tensor | None = None  # (N,) bool, the latched side

    def __call__(self, obs: TensorDict) -> Tensor:
        centres = gate_centres(obs["waypoints"])
        flip = ((centres[:, 1, 1] - centres[:, 0, 1]) > 0) != self.left
        if self.last is None or self.last.shape != centres.shape:  # a new batch of episodes
            self.flip = flip
        else:
            new = (centres[:, 0] - self.last[:, 1]).norm(dim=-1) < (centres[:, 0] - self.last[:, 0]).norm(dim=-1)
            self.flip = torch.where(new, flip, self.flip)
        self.last = centres
        image = self.mirror.actions(self.policy(_mirrored(self.mirror, obs)))
        return torch.where(self.flip.unsqueeze(-1), image, self.policy(obs))


class Symmetrized:
    """f made symmetric (``average``) or f's mirror image alone, for a policy of the state,
    waypoints, last_action and depth groups."""

    def __init__(self, policy, average: bool) -> None:
        self.policy, self.average = policy, average
        self.obs_dims = getattr(policy, "obs_dims", None)
        self.mirror = _observation_mirror()

    def __call__(self, obs: TensorDict) -> Tensor:
        image = self.mirror.actions(self.policy(_mirrored(self.mirror, obs)))
        return 0.5 * (self.policy(obs) + image) if self.average else image


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("sym", "mirror", "left", "right"))
    parser.add_argument("suite")
    parser.add_argument("checkpoint")
    parser.add_argument("out")
    parser.add_argument("--mirror", action="store_true", help="fly the tracks' mirror images")
    args = parser.parse_args()
    load = rollout.resolve_policy
    wrap = {"sym": lambda f: Symmetrized(f, average=True), "mirror": lambda f: Symmetrized(f, average=False),
            "left": lambda f: Canonical(f, left=True), "right": lambda f: Canonical(f, left=False)}[args.mode]
    rollout.resolve_policy = lambda spec, env, device: wrap(load(spec, env, device))
    try:
        evaluate(suite=args.suite, policy=args.checkpoint, out_dir=args.out, progress=False, mirror=args.mirror)
    except DroneraceError as exc:  # a missing checkpoint, an unknown suite: the evaluator's own message
        sys.exit(f"symmetrized_eval: {exc}")


if __name__ == "__main__":
    main()
