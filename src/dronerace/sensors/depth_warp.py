"""Warp depth renderer: per-env frustum culling into image tiles, then exact analytic hits.

A first kernel (one thread per env) culls every primitive against each image tile's frustum
(the tile's four bounding planes through the camera centre, the image plane and the far clip),
using the primitive's exact support function, and lists the survivors per tile, sorted by the
nearest depth any of their points can have. A second kernel (one thread per ray on a GPU, per
image row on the CPU) tests each ray's tile list front to back and stops at the first primitive
that lies wholly beyond its best hit. Culling is conservative (``CULL_SLACK``), so the depth
equals a test of every primitive; the hit math mirrors :mod:`dronerace.sensors.depth_torch`
(intervals ``[t_in, t_out]`` inside each solid, depth = smallest ``t >= 0``). Rays are scaled
to unit optical-axis component, so the ray parameter is the planar depth. CPU launches run on
one OS thread each and release the GIL, so :class:`WarpDepth` splits the env range over
``cpu_threads`` Python threads (each launch takes an env offset).

Why not a BVH: a ray of an env holds ~65 (level 1) to ~320 (level 4) primitives and hits one or
two; Warp's CPU BVH traversal is scalar and unordered, and cost 2.5x more per frame than this
(docs/camera.md, Performance).
"""

from __future__ import annotations

import contextlib
import itertools
import math
from concurrent.futures import ThreadPoolExecutor

import torch
import warp as wp
from torch import Tensor

from dronerace.sensors.prims import PackedPrims
from dronerace.world.scene import Kind

# forward-only kernels; -O3 instead of the CPU default -O2
wp.set_module_options({"enable_backward": False, "optimization_level": 3})
_INF = wp.constant(float("inf"))
_PARALLEL_EPS = wp.constant(1.0e-12)
_BOX = wp.constant(int(Kind.BOX))
_CAPSULE = wp.constant(int(Kind.CAPSULE))
_CYLINDER = wp.constant(int(Kind.CYLINDER))
_SPHERE = wp.constant(int(Kind.SPHERE))

CULL_SLACK = 1.0e-3
"""m: margin of the frustum culling against float32 round-off (a primitive is dropped only when it
lies more than this outside a tile's frustum)."""
TILE_CAPACITY = 128
"""Primitives listed per tile; a tile with more falls back to testing all of its env's slots."""
_SLACK = wp.constant(CULL_SLACK)


@wp.func
def _slab(o: float, d: float, h: float) -> wp.vec2:
    """Interval inside |o + t d| <= h."""
    if d == 0.0:
        if wp.abs(o) <= h:
            return wp.vec2(-_INF, _INF)
        return wp.vec2(_INF, -_INF)
    t1 = (-h - o) / d
    t2 = (h - o) / d
    return wp.vec2(wp.min(t1, t2), wp.max(t1, t2))


@wp.func
def _intersect(u: wp.vec2, v: wp.vec2) -> wp.vec2:
    """Intersection, an empty result normalised to (inf, -inf)."""
    t_in = wp.max(u[0], v[0])
    t_out = wp.min(u[1], v[1])
    if t_in > t_out:
        return wp.vec2(_INF, -_INF)
    return wp.vec2(t_in, t_out)


@wp.func
def _union(u: wp.vec2, v: wp.vec2) -> wp.vec2:
    """Hull of two intervals (exact for the convex parts of a capsule)."""
    return wp.vec2(wp.min(u[0], v[0]), wp.max(u[1], v[1]))


@wp.func
def _quadratic(a: float, b: float, c: float) -> wp.vec2:
    """Interval where a t^2 + 2 b t + c <= 0, for a > 0."""
    disc = b * b - a * c
    if disc < 0.0:
        return wp.vec2(_INF, -_INF)
    s = wp.sqrt(disc)
    return wp.vec2((-b - s) / a, (-b + s) / a)


@wp.func
def _sphere(o: wp.vec3, d: wp.vec3, r: float) -> wp.vec2:
    a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    b = o[0] * d[0] + o[1] * d[1] + o[2] * d[2]
    c = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] - r * r
    return _quadratic(a, b, c)


@wp.func
def _side(o: wp.vec3, d: wp.vec3, r: float) -> wp.vec3:
    """Interval inside the infinite cylinder x^2 + y^2 <= r^2 as (t_in, t_out, parallel flag)."""
    a = d[0] * d[0] + d[1] * d[1]
    c = o[0] * o[0] + o[1] * o[1] - r * r
    if a <= _PARALLEL_EPS:
        if c <= 0.0:
            return wp.vec3(-_INF, _INF, 1.0)
        return wp.vec3(_INF, -_INF, 1.0)
    iv = _quadratic(a, o[0] * d[0] + o[1] * d[1], c)
    return wp.vec3(iv[0], iv[1], 0.0)


@wp.func
def _cylinder(o: wp.vec3, d: wp.vec3, r: float, hz: float) -> wp.vec2:
    """Flat-capped cylinder, axis = local z."""
    side = _side(o, d, r)
    return _intersect(wp.vec2(side[0], side[1]), _slab(o[2], d[2], hz))


@wp.func
def _cap_end(o: wp.vec3, d: wp.vec3, r: float, hz: float, t: float, pick: int) -> float:
    """Where the capsule boundary is crossed near the infinite-cylinder crossing ``t``.

    Within |z| <= hz that crossing is on the capsule; beyond an end the crossing is on that end's
    ball (the ball fills the cylinder's cross-section at the end plane). pick 0 = entry, 1 = exit.
    """
    z = o[2] + t * d[2]
    if wp.abs(z) <= hz:
        return t
    cap = wp.vec3(0.0, 0.0, wp.sign(z) * hz)
    return _sphere(o - cap, d, r)[pick]


@wp.func
def _capsule(o: wp.vec3, d: wp.vec3, r: float, hz: float) -> wp.vec2:
    """Capsule = points within r of the segment |z| <= hz; computes the end balls only when needed."""
    side = _side(o, d, r)
    if side[0] > side[1]:
        return wp.vec2(_INF, -_INF)  # the capsule lies inside its infinite cylinder
    cap = wp.vec3(0.0, 0.0, hz)
    if side[2] > 0.0:  # along the axis: the hull of both balls covers the body
        return _union(_sphere(o - cap, d, r), _sphere(o + cap, d, r))
    return wp.vec2(_cap_end(o, d, r, hz, side[0], 0), _cap_end(o, d, r, hz, side[1], 1))


@wp.func
def _interval(kind: int, o: wp.vec3, d: wp.vec3, size: wp.vec3) -> wp.vec2:
    """Ray-parameter interval inside one primitive, in its local frame."""
    if kind == _BOX:
        sx = _slab(o[0], d[0], size[0])
        sy = _slab(o[1], d[1], size[1])
        sz = _slab(o[2], d[2], size[2])
        return wp.vec2(wp.max(wp.max(sx[0], sy[0]), sz[0]), wp.min(wp.min(sx[1], sy[1]), sz[1]))
    if kind == _CYLINDER:
        return _cylinder(o, d, size[0], size[1])
    if kind == _CAPSULE:
        return _capsule(o, d, size[0], size[1])
    return _sphere(o, d, size[0])


@wp.func
def _support(kind: int, m: wp.vec3, size: wp.vec3) -> float:
    """Largest extent of a centred primitive along the unit vector m (its local frame) [m]."""
    if kind == _BOX:
        return wp.abs(m[0]) * size[0] + wp.abs(m[1]) * size[1] + wp.abs(m[2]) * size[2]
    if kind == _CAPSULE:
        return wp.abs(m[2]) * size[1] + size[0]
    if kind == _CYLINDER:
        return wp.abs(m[2]) * size[1] + size[0] * wp.sqrt(wp.max(m[0] * m[0] + m[1] * m[1], 0.0))
    return size[0]


@wp.func
def _outside(c: wp.vec3, cam_to_local: wp.mat33, kind: int, size: wp.vec3, n: wp.vec3) -> int:
    """1 if the primitive (centre c, camera frame) lies beyond the plane n . x = 0 (n inward), else 0."""
    if wp.dot(n, c) + _support(kind, cam_to_local @ n, size) + _SLACK < 0.0:
        return 1
    return 0


@wp.kernel
def _cull_kernel(
    env0: int, num_prims: int, cam_pos_w: wp.array(dtype=wp.vec3), cam_rot_w: wp.array(dtype=wp.mat33),
    prim_pos_w: wp.array(dtype=wp.vec3), prim_rot_lw: wp.array(dtype=wp.mat33), prim_size: wp.array(dtype=wp.vec3),
    prim_kind: wp.array(dtype=wp.int32), col_planes: wp.array(dtype=wp.vec3), row_planes: wp.array(dtype=wp.vec3),
    max_depth: float, cand: wp.array3d(dtype=wp.int32), cand_near: wp.array3d(dtype=float),
    count: wp.array2d(dtype=wp.int32), o_local: wp.array(dtype=wp.vec3),
):
    e = env0 + wp.tid()
    o = cam_pos_w[e]
    rot = cam_rot_w[e]  # camera -> world
    tile_cols = col_planes.shape[0] / 2
    tile_rows = row_planes.shape[0] / 2
    capacity = cand.shape[2]
    for t in range(tile_cols * tile_rows):
        count[e, t] = 0
    for slot in range(num_prims):
        k = e * num_prims + slot
        kind = int(prim_kind[k])
        if kind >= 0:
            c = wp.transpose(rot) @ (prim_pos_w[k] - o)
            o_local[k] = prim_rot_lw[k] @ (o - prim_pos_w[k])  # the camera centre in the primitive's frame
            to_local = prim_rot_lw[k] @ rot
            size = prim_size[k]
            reach = _support(kind, to_local @ wp.vec3(1.0, 0.0, 0.0), size) + _SLACK
            near = c[0] - reach  # no point of the primitive lies nearer along the optical axis
            if c[0] + reach >= 0.0 and near <= max_depth:  # not behind the camera, not beyond the far clip
                # the row tests do not depend on the column: once per primitive, bit r = row r passes
                # (at most 32 rows: tile_size)
                rows = int(0)
                for row in range(tile_rows):
                    if _outside(c, to_local, kind, size, row_planes[2 * row]) + _outside(
                            c, to_local, kind, size, row_planes[2 * row + 1]) == 0:
                        rows = rows | (1 << row)
                if rows != 0:
                    for col in range(tile_cols):
                        if _outside(c, to_local, kind, size, col_planes[2 * col]) + _outside(
                                c, to_local, kind, size, col_planes[2 * col + 1]) == 0:
                            for row in range(tile_rows):
                                if (rows >> row) & 1 == 1:
                                    _list_add(cand, cand_near, count, e, col * tile_rows + row, k, near, capacity)


@wp.func
def _list_add(cand: wp.array3d(dtype=wp.int32), cand_near: wp.array3d(dtype=float),
              count: wp.array2d(dtype=wp.int32), e: int, t: int, k: int, near: float, capacity: int):
    """Insert primitive k into tile t's list, kept sorted by ``near`` (ascending); count beyond capacity."""
    n = count[e, t]
    if n < capacity:
        m = n
        while m > 0 and cand_near[e, t, m - 1] > near:
            cand[e, t, m] = cand[e, t, m - 1]
            cand_near[e, t, m] = cand_near[e, t, m - 1]
            m = m - 1
        cand[e, t, m] = k
        cand_near[e, t, m] = near
    count[e, t] = n + 1


@wp.func
def _hit(k: int, o_local: wp.array(dtype=wp.vec3), d: wp.vec3, best: float,
         prim_rot_lw: wp.array(dtype=wp.mat33), prim_size: wp.array(dtype=wp.vec3),
         prim_kind: wp.array(dtype=wp.int32)) -> float:
    """``best`` lowered to the entry depth of primitive k if the ray o + t d (t >= 0) meets it."""
    kind = int(prim_kind[k])
    if kind < 0:
        return best
    rot = prim_rot_lw[k]
    iv = _interval(kind, o_local[k], rot @ d, prim_size[k])
    if iv[0] <= iv[1] and iv[1] >= 0.0:
        return wp.min(best, wp.max(iv[0], 0.0))
    return best


@wp.func
def _ray_depth(
    e: int, j: int, i: int, num_prims: int, tile: int, cam_pos_w: wp.array(dtype=wp.vec3),
    cam_rot_w: wp.array(dtype=wp.mat33), ground_z: wp.array(dtype=float), o_local: wp.array(dtype=wp.vec3),
    prim_rot_lw: wp.array(dtype=wp.mat33), prim_size: wp.array(dtype=wp.vec3),
    prim_kind: wp.array(dtype=wp.int32), dirs_c: wp.array2d(dtype=wp.vec3), max_depth: float,
    cand: wp.array3d(dtype=wp.int32), cand_near: wp.array3d(dtype=float), count: wp.array2d(dtype=wp.int32),
) -> float:
    """Planar depth of ray (j, i) of env e: the ground, then its tile's list front to back."""
    o = cam_pos_w[e]
    d = cam_rot_w[e] @ dirs_c[j, i]
    best = max_depth
    gz = ground_z[e]
    if o[2] <= gz:
        best = 0.0
    elif d[2] < 0.0:
        best = wp.min(best, (gz - o[2]) / d[2])
    t = (i / tile) * ((dirs_c.shape[0] + tile - 1) / tile) + j / tile
    n = count[e, t]
    if n <= cand.shape[2]:
        for m in range(n):
            # front to back: a primitive whose nearest point lies beyond the best hit cannot lower it
            if cand_near[e, t, m] - _SLACK >= best:
                break
            best = _hit(cand[e, t, m], o_local, d, best, prim_rot_lw, prim_size, prim_kind)
    else:  # the tile's list overflowed: every slot of the env
        for slot in range(num_prims):
            best = _hit(e * num_prims + slot, o_local, d, best, prim_rot_lw, prim_size, prim_kind)
    return best


@wp.kernel
def _depth_kernel(
    env0: int, num_prims: int, tile: int, cam_pos_w: wp.array(dtype=wp.vec3), cam_rot_w: wp.array(dtype=wp.mat33),
    ground_z: wp.array(dtype=float), o_local: wp.array(dtype=wp.vec3),
    prim_rot_lw: wp.array(dtype=wp.mat33), prim_size: wp.array(dtype=wp.vec3),
    prim_kind: wp.array(dtype=wp.int32), dirs_c: wp.array2d(dtype=wp.vec3), max_depth: float,
    cand: wp.array3d(dtype=wp.int32), cand_near: wp.array3d(dtype=float), count: wp.array2d(dtype=wp.int32),
    depth: wp.array3d(dtype=float),
):
    """One thread per ray (GPU)."""
    e_local, j, i = wp.tid()
    e = env0 + e_local
    depth[e, j, i] = _ray_depth(e, j, i, num_prims, tile, cam_pos_w, cam_rot_w, ground_z, o_local, prim_rot_lw,
                                prim_size, prim_kind, dirs_c, max_depth, cand, cand_near, count)


@wp.kernel
def _depth_row_kernel(
    env0: int, num_prims: int, tile: int, cam_pos_w: wp.array(dtype=wp.vec3), cam_rot_w: wp.array(dtype=wp.mat33),
    ground_z: wp.array(dtype=float), o_local: wp.array(dtype=wp.vec3),
    prim_rot_lw: wp.array(dtype=wp.mat33), prim_size: wp.array(dtype=wp.vec3),
    prim_kind: wp.array(dtype=wp.int32), dirs_c: wp.array2d(dtype=wp.vec3), max_depth: float,
    cand: wp.array3d(dtype=wp.int32), cand_near: wp.array3d(dtype=float), count: wp.array2d(dtype=wp.int32),
    depth: wp.array3d(dtype=float),
):
    """One thread per image row (CPU: Warp's per-thread overhead is a large share of a cheap ray)."""
    e_local, j = wp.tid()
    e = env0 + e_local
    for i in range(dirs_c.shape[1]):
        depth[e, j, i] = _ray_depth(e, j, i, num_prims, tile, cam_pos_w, cam_rot_w, ground_z, o_local,
                                    prim_rot_lw, prim_size, prim_kind, dirs_c, max_depth, cand, cand_near, count)


def tile_size(height: int, width: int) -> int:
    """Tile edge [px]: 4 (measured best at 32x18 and 64x36), growing with the image so that a
    tile list stays small in memory (about 32 tiles across the longer side)."""
    return max(4, -(-max(height, width) // 32))


def tile_planes(slopes: Tensor, tile: int, axis: int) -> list[tuple[float, float, float]]:
    """Inward unit normals (camera frame, FLU) of the two planes through the camera centre that
    bound each tile's rays along one image axis.

    Args:
        slopes: (K,) the rays' y (axis 1, one per column) or z (axis 2, one per row) components,
            their x component being 1 (:func:`dronerace.sensors.pinhole.ray_dirs_c`).
        tile: rays per tile along this axis.
        axis: 1 for columns, 2 for rows.

    Returns:
        2 * ceil(K / tile) normals: the lower and the upper plane of each tile, in order.
    """
    planes = []
    for start in range(0, slopes.numel(), tile):
        part = slopes[start:start + tile]
        for slope, sign in ((float(part.min()), 1.0), (float(part.max()), -1.0)):
            norm = math.hypot(1.0, slope)
            n = [-sign * slope / norm, 0.0, 0.0]
            n[axis] = sign / norm
            planes.append(tuple(n))
    return planes


class WarpDepth:
    """Persistent Warp state of one scene layout: packed primitives, tile lists, threads.

    The packed primitives change only by :meth:`update`; :meth:`render` culls them afresh for
    every frame (the cameras move), so a scene change costs only the copy of its rows.
    """

    def __init__(self, prims: PackedPrims, num_envs: int, num_prims: int, device: torch.device,
                 cpu_threads: int):
        self._pool: ThreadPoolExecutor | None = None
        wp.init()  # must precede wp.from_torch
        self.num_envs, self.num_prims = num_envs, num_prims
        self.torch_device = device
        self.wp_device = wp.device_from_torch(device)
        self._prims = PackedPrims(**{k: v.clone().contiguous() for k, v in vars(prims).items()})
        pr = self._prims
        self._wp = [wp.from_torch(pr.pos_w, dtype=wp.vec3), wp.from_torch(pr.rot_lw, dtype=wp.mat33),
                    wp.from_torch(pr.size, dtype=wp.vec3), wp.from_torch(pr.kind, dtype=wp.int32)]
        # per frame, the camera centre in each primitive's frame (written by the culling kernel)
        self._o_local = wp.empty(num_envs * num_prims, dtype=wp.vec3, device=self.wp_device)
        self._tiles: tuple | None = None  # (dirs key, tile, col planes, row planes, cand, cand_near, count)
        threads = cpu_threads if self.wp_device.is_cpu else 1
        bounds = torch.linspace(0, num_envs, threads + 1).round().long().tolist()
        self._splits = [(a, b - a) for a, b in itertools.pairwise(bounds) if b > a]
        self._pool = ThreadPoolExecutor(len(self._splits)) if len(self._splits) > 1 else None

    def update(self, env_ids: Tensor, prims: PackedPrims) -> None:
        """Write the packed rows of ``env_ids`` (prims from :func:`pack_prims` of those envs)."""
        rows = (env_ids.to(self.torch_device).unsqueeze(1) * self.num_prims
                + torch.arange(self.num_prims, device=self.torch_device)).reshape(-1)
        for name, value in vars(prims).items():
            getattr(self._prims, name)[rows] = value

    def render(self, ground_z: Tensor, cam_pos_w: Tensor, cam_rot_w: Tensor, dirs_c: Tensor,
               max_depth: float) -> Tensor:
        """Planar depth [m] in [0, max_depth], (N, H, W); arguments as :func:`depth_torch.render_torch`."""
        h, w = dirs_c.shape[:2]
        tile, col_planes, row_planes, cand, cand_near, count = self._tile_state(dirs_c)
        depth = torch.empty(self.num_envs, h, w, device=self.torch_device)
        # Warp views do not own memory: keep the contiguous copies alive until the launches end
        keep = (cam_pos_w.contiguous(), cam_rot_w.contiguous(), ground_z.float().contiguous(),
                dirs_c.contiguous())
        pose = [wp.from_torch(keep[0], dtype=wp.vec3), wp.from_torch(keep[1], dtype=wp.mat33)]
        dirs = wp.from_torch(keep[3], dtype=wp.vec3)
        ground = wp.from_torch(keep[2], dtype=wp.float32)
        out = wp.from_torch(depth, dtype=wp.float32)
        pos, rot, size, kind = self._wp

        def launch(split: tuple[int, int]) -> None:
            env0, num = split
            wp.launch(_cull_kernel, dim=num, device=self.wp_device,
                      inputs=[env0, self.num_prims, *pose, pos, rot, size, kind, col_planes, row_planes,
                              float(max_depth), cand, cand_near, count, self._o_local])
            kernel, dim = (_depth_row_kernel, (num, h)) if self.wp_device.is_cpu else (_depth_kernel, (num, h, w))
            wp.launch(kernel, dim=dim, device=self.wp_device,
                      inputs=[env0, self.num_prims, tile, *pose, ground, self._o_local, rot, size, kind, dirs,
                              float(max_depth), cand, cand_near, count, out])

        if self._pool is None:
            with self._torch_stream():
                launch(self._splits[0])
        else:
            list(self._pool.map(launch, self._splits))
        return depth

    def _tile_state(self, dirs_c: Tensor) -> tuple:
        """Tile size, tile planes and the per-tile lists for these ray directions (built once)."""
        key = (dirs_c.data_ptr(), tuple(dirs_c.shape))
        if self._tiles is None or self._tiles[0] != key:
            h, w = dirs_c.shape[:2]
            tile = tile_size(h, w)
            host = dirs_c.detach().cpu()
            cols = wp.array(tile_planes(host[0, :, 1], tile, 1), dtype=wp.vec3, device=self.wp_device)
            rows = wp.array(tile_planes(host[:, 0, 2], tile, 2), dtype=wp.vec3, device=self.wp_device)
            num_tiles = -(-h // tile) * -(-w // tile)
            capacity = min(self.num_prims, TILE_CAPACITY)
            cand = wp.empty((self.num_envs, num_tiles, capacity), dtype=wp.int32, device=self.wp_device)
            cand_near = wp.empty((self.num_envs, num_tiles, capacity), dtype=wp.float32, device=self.wp_device)
            count = wp.empty((self.num_envs, num_tiles), dtype=wp.int32, device=self.wp_device)
            self._tiles = (key, tile, cols, rows, cand, cand_near, count)
        return self._tiles[1:]

    def close(self) -> None:
        """Stop the worker threads."""
        if self._pool is not None:
            self._pool.shutdown(wait=False)
            self._pool = None

    def __del__(self) -> None:
        self.close()

    def _torch_stream(self) -> contextlib.AbstractContextManager:
        """On CUDA, run Warp work on torch's current stream, ordered with the torch ops around it."""
        if self.wp_device.is_cpu:
            return contextlib.nullcontext()
        return wp.ScopedStream(wp.stream_from_torch(self.torch_device))
