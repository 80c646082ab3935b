"""Diagnostic (docs/recipes.md, *A heavier crash penalty, and a symmetrized policy at deploy time*):
evaluate a flat-depth training checkpoint made left-right symmetric at deploy time.

    .venv/bin/python scripts/symmetrized_eval.py sym|mirror SUITE CHECKPOINT OUT_DIR [--mirror]

``sym`` flies pi(o) = (f(o) + A f(M o)) / 2, with M the mirror of the observation groups (the
depth image flipped left-right) and A that of the action (``dronerace.learn.symmetry``); ``mirror``
flies A f(M o) alone, which on the mirrored tracks (``--mirror``) is f's own flight mirrored up to
float rounding (a check of the maps). Everything else is ``dronerace eval``'s: the checkpoint's env,
the suite's seeds, the run directory. It wraps the evaluator's policy loader, so it is a script for
this one measurement, not a CLI option.
"""

from __future__ import annotations

import argparse
import sys

from tensordict import TensorDict
from torch import Tensor

import dronerace.evaluate.rollout as rollout
from dronerace.app.evaluate import evaluate
from dronerace.errors import DroneraceError
from dronerace.learn.symmetry import ObservationMirror


class Symmetrized:
    """f made symmetric (``average``) or f's mirror image alone, for a policy of the state,
    waypoints, last_action and depth groups."""

    def __init__(self, policy, average: bool) -> None:
        self.policy, self.average = policy, average
        self.obs_dims = getattr(policy, "obs_dims", None)
        self.mirror = ObservationMirror(["state", "waypoints", "last_action"], depth_resolution=None)

    def __call__(self, obs: TensorDict) -> Tensor:
        mirrored = self.mirror.observations(obs)
        mirrored["depth"] = obs["depth"].flip(-1)  # the raw (N, 1, H, W) image: columns reversed
        image = self.mirror.actions(self.policy(mirrored))
        return 0.5 * (self.policy(obs) + image) if self.average else image


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("sym", "mirror"))
    parser.add_argument("suite")
    parser.add_argument("checkpoint")
    parser.add_argument("out")
    parser.add_argument("--mirror", action="store_true", help="fly the tracks' mirror images")
    args = parser.parse_args()
    load = rollout.resolve_policy
    rollout.resolve_policy = lambda spec, env, device: Symmetrized(load(spec, env, device), args.mode == "sym")
    try:
        evaluate(suite=args.suite, policy=args.checkpoint, out_dir=args.out, progress=False, mirror=args.mirror)
    except DroneraceError as exc:  # a missing checkpoint, an unknown suite: the evaluator's own message
        sys.exit(f"symmetrized_eval: {exc}")


if __name__ == "__main__":
    main()
