"""Exact minimum clearances of the drone to the scene, for the safety margins.

Two quantities, both minima over the physics substeps of an episode, against every active
primitive (obstacles and gates) and the ground:

* **centre**: signed distance of the body origin (the paper's "distance between the
  trajectory and the obstacle"; the original measured it with a cube map of depth cameras at
  the body centre). Computed online, per env step, by :func:`step_centre_clearance`.
* **body**: signed distance of the collision box (<= 0 in contact). Exact box distances are
  costly, so :func:`body_clearance` runs after the rollout and only on the steps that can hold
  their episode's minimum: as the box lies within ``reach`` of the body origin and contains it,
  ``centre - reach <= body <= centre`` at every pose, so a step whose centre minimum exceeds the
  episode's centre minimum by more than ``reach`` cannot be the episode's body minimum.

The centre query is pruned too: a step's points lie within ``e`` of the centre m of their bounding
box (e: half its diagonal), so each is at least ``|m - c| - e - r`` away from a primitive of centre
c and bounding radius r (the primitive lies inside that sphere). The exact query runs on
the K primitives with the smallest such bound over the step; the result is exact whenever it is
no larger than the (K+1)-th smallest bound, which no other primitive can beat. Envs where that
certificate fails are recomputed against the whole scene.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from dronerace.world._geom import norm3
from dronerace.world.config import DroneBox
from dronerace.world.distance import drone_clearance, signed_distance
from dronerace.world.scene import Scene

NEAREST = 12
"""K: primitives per env measured exactly by the pruned centre query."""
CHUNK_STEPS = 512
"""env steps per exact box-clearance batch (S poses each)."""


def step_centre_clearance(scene: Scene, pos_w: Tensor, nearest: int = NEAREST) -> Tensor:
    """Minimum signed distance of the body origin over one step's substeps.

    Args:
        scene: N envs.
        pos_w: (N, S, 3) m, world frame: body origin after each substep.
        nearest: K, primitives per env measured exactly (then certified, see the module doc).

    Returns:
        (N,) m; +inf for an env with nothing to measure to.
    """
    if scene.num_prims <= nearest:
        return signed_distance(scene, pos_w, ground=True).amin(1)
    lo, hi = pos_w.amin(1), pos_w.amax(1)  # the step's path lies in this box: within `spread` of `mid`
    mid, spread = (lo + hi) * 0.5, norm3(hi - lo) * 0.5
    gap = norm3(mid.unsqueeze(1) - scene.pos_w) - spread.unsqueeze(1)  # (N, P), <= every substep's
    lower = (gap - scene.bounding_radius()).masked_fill(~scene.active, math.inf)
    bound, idx = lower.topk(nearest + 1, dim=1, largest=False)
    centre = signed_distance(_gather(scene, idx[:, :nearest]), pos_w, ground=True).amin(1)
    bad = (centre > bound[:, nearest]).nonzero().squeeze(-1)
    if bad.numel():
        centre[bad] = signed_distance(scene.select(bad), pos_w[bad], ground=True).amin(1)
    return centre


def body_clearance(scene: Scene, pos_w: Tensor, quat_w: Tensor, centre: Tensor, episode_id: Tensor,
                   active: Tensor, box: DroneBox) -> Tensor:
    """Minimum collision-box clearance of each step that can hold its episode's minimum.

    Args:
        scene: N envs (fixed over the rollout).
        pos_w: (N, T, S, 3) m, world frame: body origin at each substep.
        quat_w: (N, T, S, 4) (w, x, y, z), body -> world.
        centre: (N, T) m: each step's centre clearance (:func:`step_centre_clearance`).
        episode_id: (N, T) long: episode of each step.
        active: (N, T) bool: steps of kept episodes.

    Returns:
        (N, T) m: the box clearance minimum over each candidate step's substeps, +inf on the
        other steps (so the minimum over an episode's steps is its exact body margin).
    """
    n, t, s = pos_w.shape[:3]
    num = int(episode_id.max()) + 1
    ep_min = torch.full((num,), math.inf).scatter_reduce(0, episode_id[active], centre[active], "amin")
    cand = active & torch.isfinite(centre) & (centre <= ep_min[episode_id] + box.reach)
    env, step = cand.nonzero(as_tuple=True)
    out = torch.full((n, t), math.inf)
    for lo in range(0, env.numel(), CHUNK_STEPS):  # bounded memory for long hovering episodes
        e, k = env[lo:lo + CHUNK_STEPS], step[lo:lo + CHUNK_STEPS]
        d = drone_clearance(scene.select(e.repeat_interleave(s)), pos_w[e, k].reshape(-1, 3),
                            quat_w[e, k].reshape(-1, 4), box, ground=True)
        out[e, k] = d.view(-1, s).amin(1)
    return out


def _gather(scene: Scene, idx: Tensor) -> Scene:
    """The primitives ``idx`` ((N, K) long) of each env, ground kept."""
    def take(x: Tensor) -> Tensor:
        return x.gather(1, idx.view(*idx.shape, *([1] * (x.dim() - 2))).expand(*idx.shape, *x.shape[2:]))

    return Scene(kind=take(scene.kind), pos_w=take(scene.pos_w), quat_w=take(scene.quat_w),
                 size=take(scene.size), active=take(scene.active), tag=take(scene.tag),
                 ground_z=scene.ground_z)
