"""Warp depth renderer: one grouped ``wp.Bvh`` over the primitives' AABBs, exact analytic hits.

Every env's P slots form one group (group id = env id), so a ray walks only its own env's
subtree (``bvh_get_group_root``). The hit math mirrors :mod:`dronerace.sensors.depth_torch`
(intervals ``[t_in, t_out]`` inside each solid, depth = smallest ``t >= 0``) and shrinks the
query's ``max_dist`` to the closest hit so far. Rays are scaled to unit optical-axis
component, so the ray parameter is the planar depth. CPU launches run on one OS thread each
and release the GIL, so :class:`WarpDepth` splits the env range over ``cpu_threads`` Python
threads (each launch takes an env offset).
"""

from __future__ import annotations

import contextlib
import itertools
from concurrent.futures import ThreadPoolExecutor

import torch
import warp as wp
from torch import Tensor

from dronerace.sensors.config import BvhUpdate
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


@wp.kernel
def _group_roots_kernel(bvh: wp.uint64, roots: wp.array(dtype=int)):
    e = wp.tid()
    roots[e] = wp.bvh_get_group_root(bvh, e)


@wp.kernel
def _depth_kernel(
    bvh: wp.uint64, roots: wp.array(dtype=int), env0: int, cam_pos_w: wp.array(dtype=wp.vec3), cam_rot_w: wp.array(dtype=wp.mat33),
    ground_z: wp.array(dtype=float), prim_pos_w: wp.array(dtype=wp.vec3),
    prim_rot_lw: wp.array(dtype=wp.mat33), prim_size: wp.array(dtype=wp.vec3),
    prim_kind: wp.array(dtype=wp.int32), dirs_c: wp.array2d(dtype=wp.vec3), max_depth: float,
    depth: wp.array3d(dtype=float),
):
    e_local, j, i = wp.tid()
    e = env0 + e_local
    o = cam_pos_w[e]
    d = cam_rot_w[e] @ dirs_c[j, i]
    best = max_depth
    gz = ground_z[e]
    if o[2] <= gz:
        best = 0.0
    elif d[2] < 0.0:
        best = wp.min(best, (gz - o[2]) / d[2])
    query = wp.bvh_query_ray(bvh, o, d, roots[e])
    k = int(0)  # noqa: UP018, RUF046  (Warp needs the cast to declare a mutable int)
    while wp.bvh_query_next(query, k, best):
        kind = int(prim_kind[k])
        if kind >= 0:
            rot = prim_rot_lw[k]
            iv = _interval(kind, rot @ (o - prim_pos_w[k]), rot @ d, prim_size[k])
            if iv[0] <= iv[1] and iv[1] >= 0.0:
                best = wp.min(best, wp.max(iv[0], 0.0))
    depth[e, j, i] = best


class WarpDepth:
    """Persistent Warp state of one scene layout: packed primitives, the grouped BVH, threads.

    The BVH is built at construction and changed only by :meth:`update`; :meth:`render` never
    touches it, so an unchanged scene costs no BVH work per frame.
    """

    def __init__(self, prims: PackedPrims, num_envs: int, num_prims: int, device: torch.device,
                 cpu_threads: int, bvh_update: BvhUpdate):
        self._pool: ThreadPoolExecutor | None = None
        wp.init()  # must precede wp.from_torch
        self.num_envs, self.num_prims = num_envs, num_prims
        self.torch_device = device
        self.wp_device = wp.device_from_torch(device)
        self._bvh_update = bvh_update
        self._prims = PackedPrims(**{k: v.clone().contiguous() for k, v in vars(prims).items()})
        groups = torch.arange(num_envs, device=device, dtype=torch.int32).repeat_interleave(num_prims)
        self._groups = groups.contiguous()
        pr = self._prims
        self._wp = {
            "pos": wp.from_torch(pr.pos_w, dtype=wp.vec3), "rot": wp.from_torch(pr.rot_lw, dtype=wp.mat33),
            "size": wp.from_torch(pr.size, dtype=wp.vec3), "kind": wp.from_torch(pr.kind, dtype=wp.int32),
            "lower": wp.from_torch(pr.lower_w, dtype=wp.vec3), "upper": wp.from_torch(pr.upper_w, dtype=wp.vec3),
        }
        with self._torch_stream():
            self.bvh = wp.Bvh(self._wp["lower"], self._wp["upper"],
                              groups=wp.from_torch(self._groups, dtype=wp.int32))
            # each ray would otherwise pay two binary searches and an LCA walk to find its subtree
            self._roots = wp.empty(num_envs, dtype=int, device=self.wp_device)
            self._find_roots()
        threads = cpu_threads if self.wp_device.is_cpu else 1
        bounds = torch.linspace(0, num_envs, threads + 1).round().long().tolist()
        self._splits = [(a, b - a) for a, b in itertools.pairwise(bounds) if b > a]
        self._pool = ThreadPoolExecutor(len(self._splits)) if len(self._splits) > 1 else None

    def update(self, env_ids: Tensor, prims: PackedPrims) -> None:
        """Write the packed rows of ``env_ids`` (prims from :func:`pack_prims` of those envs) and update the BVH."""
        rows = (env_ids.to(self.torch_device).unsqueeze(1) * self.num_prims
                + torch.arange(self.num_prims, device=self.torch_device)).reshape(-1)
        for name, value in vars(prims).items():
            getattr(self._prims, name)[rows] = value
        with self._torch_stream():
            if self._bvh_update is BvhUpdate.REFIT:
                self.bvh.refit()
            else:
                self.bvh.rebuild()
                self._find_roots()

    def _find_roots(self) -> None:
        wp.launch(_group_roots_kernel, dim=self.num_envs, inputs=[self.bvh.id, self._roots],
                  device=self.wp_device)

    def render(self, ground_z: Tensor, cam_pos_w: Tensor, cam_rot_w: Tensor, dirs_c: Tensor,
               max_depth: float) -> Tensor:
        """Planar depth [m] in [0, max_depth], (N, H, W); arguments as :func:`depth_torch.render_torch`."""
        h, w = dirs_c.shape[:2]
        depth = torch.empty(self.num_envs, h, w, device=self.torch_device)
        # Warp views do not own memory: keep the contiguous copies alive until the launches end
        keep = (cam_pos_w.contiguous(), cam_rot_w.contiguous(), ground_z.float().contiguous(),
                dirs_c.contiguous())
        args = [
            wp.from_torch(keep[0], dtype=wp.vec3), wp.from_torch(keep[1], dtype=wp.mat33),
            wp.from_torch(keep[2], dtype=wp.float32),
            self._wp["pos"], self._wp["rot"], self._wp["size"], self._wp["kind"],
            wp.from_torch(keep[3], dtype=wp.vec3), float(max_depth),
            wp.from_torch(depth, dtype=wp.float32),
        ]

        def launch(split: tuple[int, int]) -> None:
            wp.launch(_depth_kernel, dim=(split[1], h, w), inputs=[self.bvh.id, self._roots, split[0], *args],
                      device=self.wp_device)

        if self._pool is None:
            with self._torch_stream():
                launch(self._splits[0])
        else:
            list(self._pool.map(launch, self._splits))
        return depth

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
