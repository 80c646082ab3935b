"""Triangle meshes of a scene's primitives, for independent ray casters (Open3D, trimesh).

Round kinds are surfaces of revolution with inscribed polygons, so a mesh lies slightly inside
the exact surface (silhouettes shrink by at most ``r * (1 - cos(pi / segments))``).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from dronerace.sim.frames import quat_normalize, quat_rotate
from dronerace.world.scene import Kind, Scene

_BOX_CORNERS = torch.tensor([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
_BOX_FACES = torch.tensor([  # corner index = 4 * (x > 0) + 2 * (y > 0) + (z > 0), outward winding
    [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
    [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],
])


def tessellate_env(scene: Scene, env: int, segments: int = 32,
                   ground_half_extent: float = 1000.0) -> tuple[Tensor, Tensor]:
    """One env's active primitives (and its ground, as a square) as one triangle soup.

    Args:
        scene: the scene.
        env: which env.
        segments: polygon sides of round kinds (>= 3); latitude rings use segments / 2.
        ground_half_extent: m, half side of the ground square centred on the world origin.

    Returns:
        vertices: (V, 3) float32 m, world frame; triangles: (T, 3) int64 vertex indices.
    """
    verts, tris, count = [], [], 0
    for p in torch.nonzero(scene.active[env]).flatten().tolist():
        v_l, t = _local_mesh(Kind(int(scene.kind[env, p])), scene.size[env, p].float(), segments)
        q = quat_normalize(scene.quat_w[env, p].float()).expand(v_l.shape[0], 4)
        verts.append(quat_rotate(q, v_l) + scene.pos_w[env, p].float())
        tris.append(t + count)
        count += v_l.shape[0]
    gz = float(scene.ground_z[env])
    if math.isfinite(gz):
        e = ground_half_extent
        verts.append(torch.tensor([[-e, -e, gz], [e, -e, gz], [e, e, gz], [-e, e, gz]]))
        tris.append(torch.tensor([[0, 1, 2], [0, 2, 3]]) + count)
    if not verts:
        return torch.zeros(0, 3), torch.zeros(0, 3, dtype=torch.long)
    return torch.cat(verts).float(), torch.cat(tris).long()


def _local_mesh(kind: Kind, size: Tensor, segments: int) -> tuple[Tensor, Tensor]:
    """Mesh of one primitive in its local frame."""
    r, hz = float(size[0]), float(size[1])
    half_rings = max(segments // 4, 1)
    cap = [math.pi / 2 * (1 - k / half_rings) for k in range(half_rings + 1)]  # 90 deg .. 0
    match kind:
        case Kind.BOX:
            return _BOX_CORNERS * size, _BOX_FACES.clone()
        case Kind.CYLINDER:
            profile = [(hz, 0.0), (hz, r), (-hz, r), (-hz, 0.0)]
        case Kind.CAPSULE:
            top = [(hz + r * math.sin(a), r * math.cos(a)) for a in cap]
            profile = top + [(-z, rr) for z, rr in reversed(top)]
        case Kind.SPHERE:
            top = [(r * math.sin(a), r * math.cos(a)) for a in cap]
            profile = top + [(-z, rr) for z, rr in reversed(top[:-1])]
    return _revolve(profile, segments)


def _revolve(profile: list[tuple[float, float]], segments: int) -> tuple[Tensor, Tensor]:
    """Surface of revolution about local z of a (z, radius) profile, top to bottom."""
    phi = torch.arange(segments) * (2 * math.pi / segments)
    rings = [torch.stack((rr * phi.cos(), rr * phi.sin(), torch.full_like(phi, z)), -1) for z, rr in profile]
    verts = torch.cat(rings)
    k = torch.arange(len(profile) - 1).unsqueeze(1) * segments
    s = torch.arange(segments).unsqueeze(0)
    a, b = k + s, k + (s + 1) % segments
    c, d = a + segments, b + segments
    tris = torch.cat((torch.stack((a, c, d), -1).reshape(-1, 3), torch.stack((a, d, b), -1).reshape(-1, 3)))
    return verts, tris
