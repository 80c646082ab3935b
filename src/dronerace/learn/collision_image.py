"""Collision images for DCE pretraining: the depth of a scene whose primitives are inflated by the robot.

The DCE learns to predict, per pixel, how far the *robot* (not a ray) can travel (aerial-gym-dce.md
§2.3). We render the same camera against a copy of the scene in which every primitive grows by
the robot's radius r, i.e. an approximation of the Minkowski sum of each primitive with a ball:

* SPHERE radius + r and CAPSULE radius + r: **exact** (a capsule is a segment grown by its radius);
* the ground plane raised by r: **exact**;
* CYLINDER radius + r and half-height + r: **conservative** -- the exact sum has rounded rims;
  the flat-capped cylinder adds at most r (sqrt(2) - 1) beyond it near the rim;
* BOX half-extents + r: **conservative** -- the exact sum has rounded edges and corners; the
  grown box adds at most r (sqrt(2) - 1) at an edge and r (sqrt(3) - 1) at a corner.

So the collision image never reports more free space than there is (up to the renderer's own
accuracy); it reports a little less near box edges/corners and cylinder rims. Aerial Gym's
recipe (0.4 m cubes on Canny edge pixels + 0.2 m ray shortening) is an approximation of the
same quantity from the image alone; we have the geometry, so we inflate it directly.
"""

from __future__ import annotations

from dataclasses import replace

import torch

from dronerace.world.scene import Kind, Scene


def inflate_scene(scene: Scene, radius: float) -> Scene:
    """A copy of ``scene`` with every primitive grown by ``radius`` m (see the module docstring).

    Args:
        scene: N envs, P primitives.
        radius: robot radius [m], >= 0.
    """
    grow = torch.zeros_like(scene.size)
    grow[..., 0] = radius  # box hx; radius of sphere / capsule / cylinder
    is_box = scene.kind == Kind.BOX
    is_cyl = scene.kind == Kind.CYLINDER
    grow[..., 1] = torch.where(is_box | is_cyl, radius, 0.0)  # box hy; cylinder half-height
    grow[..., 2] = torch.where(is_box, radius, 0.0)  # box hz
    return replace(scene, size=scene.size + grow * scene.active.unsqueeze(-1),
                   ground_z=scene.ground_z + radius, pos_w=scene.pos_w.clone(), quat_w=scene.quat_w.clone(),
                   kind=scene.kind.clone(), active=scene.active.clone(), tag=scene.tag.clone())
