"""Depth-camera throughput: Warp (1 vs 2 CPU threads, or CUDA), the torch oracle, Open3D/Embree.

Scenes are ``random_world(load_level(1|4), N)``; each camera sits at waypoint 0 looking at
waypoint 1 (level flight, default 30 deg up-tilted mount). Also measures what a scene change
costs (every env gets a new world: the primitives are re-packed) and whether supersampling
recovers thin branches.

    .venv/bin/python benchmarks/render.py [--quick] [--device cuda]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time
from pathlib import Path

import torch
from _common import machine_info, write_results

from dronerace.sensors.camera import DepthCamera, render_depth
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.sensors.pinhole import camera_pose_w, sample_mounts
from dronerace.sim.frames import rot_z
from dronerace.world.levels import load_level, random_world
from dronerace.world.scene import Kind, Scene

RESOLUTIONS = ((480, 270), (240, 135), (64, 36))
MAX_CALL_S = 10.0
"""Skip a measurement whose estimated single frame exceeds this [s] (warm-up + 1 run > 20 s)."""
TORCH_MAX_RAYS = 40_000
"""The brute-force torch oracle is timed only up to this many rays per frame."""
OPEN3D_MAX_ENVS = 256
"""Open3D is measured up to this N (its tessellated meshes need ~1 GB per 256 level-4 envs)."""
OPEN3D_SEGMENTS = 16
"""Polygon sides of the tessellated round primitives given to Embree."""
LOADED_ABOVE = 1.5
"""A 1-min load average above this at start or end marks the run as taken under load."""
LOADED_NOTE = (" **(other jobs loaded the 2 cores during this run: the numbers are too low and the 1 vs 2 "
               "thread comparison is meaningless; rerun on an idle machine)**")
THIN_RADIUS = 0.1
"""Capsules up to this radius [m] count as thin branches in the supersampling study."""


def make_world(level: int, n: int, seed: int, device: str) -> tuple[Scene, torch.Tensor, torch.Tensor]:
    """Level scene and camera poses: at waypoint 0, yawed toward waypoint 1."""
    world = random_world(load_level(level), n, torch.Generator().manual_seed(seed), device)
    wp = world.waypoints.pos_w
    delta = wp[:, 1] - wp[:, 0]
    drone_quat = rot_z(torch.atan2(delta[:, 1], delta[:, 0]))
    mount_pos, tilt = sample_mounts(CameraCfg(), n, torch.Generator().manual_seed(seed), device)
    pos, quat = camera_pose_w(wp[:, 0], drone_quat, mount_pos, tilt)
    return world.scene, pos, quat


def timed(fn, est_s: float, sync) -> dict | None:
    """Median wall and process-CPU time [s] of fn (None when one call is estimated > MAX_CALL_S).

    CPU time (all threads of this process) stays meaningful when other jobs load the machine.
    """
    if est_s > MAX_CALL_S:
        return None
    repeats = max(1, min(5, int(3.0 / max(est_s, 1e-3))))
    fn()
    walls, cpus = [], []
    for _ in range(repeats):
        sync()
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        sync()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return {"s": statistics.median(walls), "cpu_s": statistics.median(cpus)}


def rates(t: dict, rays: int, n: int) -> dict:
    """Throughput entries of one timing."""
    return {**t, "mrays_s": rays / t["s"] / 1e6, "frames_s": n / t["s"], "mrays_cpu_s": rays / t["cpu_s"] / 1e6}


def bench_throughput(args, sync) -> list[dict]:
    rows = []
    cuda = args.device.startswith("cuda")
    methods = {"warp1": {"cpu_threads": 1}, "warp2": {"cpu_threads": 2}, "torch": {"backend": Backend.TORCH}}
    if cuda:
        methods.pop("warp2")  # one launch on the GPU
    rate_guess = {"warp1": 5e6, "warp2": 1e7, "torch": 1e5, "open3d": 5e6}
    sizes = (16,) if args.quick else (16, 256, 1024)
    resolutions = RESOLUTIONS[2:] if args.quick else RESOLUTIONS
    for level in (1, 4):
        for n in sizes:
            scene, pos, quat = make_world(level, n, 0, args.device)
            caster = make_open3d(scene) if not cuda and n <= OPEN3D_MAX_ENVS else None
            for w, h in resolutions:
                rays = n * w * h
                row = {"level": level, "num_envs": n, "width": w, "height": h, "rays": rays}
                for name, extra in methods.items():
                    if name == "torch" and rays > TORCH_MAX_RAYS:
                        continue
                    cam = DepthCamera(CameraCfg(width=w, height=h, **extra))
                    cam.render(scene, pos, quat)  # pack the scene outside the timing
                    t = timed(lambda: cam.render(scene, pos, quat), rays / rate_guess[name], sync)  # noqa: B023
                    cam.close()
                    if t is not None:
                        rate_guess[name] = rays / t["s"]
                        row[name] = rates(t, rays, n)
                if caster is not None:
                    cfg = CameraCfg(width=w, height=h)
                    t = timed(lambda: caster.render(pos, quat, cfg), rays / rate_guess["open3d"], sync)  # noqa: B023
                    if t is not None:
                        rate_guess["open3d"] = rays / t["s"]
                        row["open3d"] = {**rates(t, rays, n), "build_s": caster.build_s,
                                         "triangles": caster.num_triangles}
                if row.get("warp2") and row.get("open3d"):
                    row["warp2_over_open3d"] = row["open3d"]["s"] / row["warp2"]["s"]
                    row["warp_over_open3d_per_cpu_s"] = row["open3d"]["cpu_s"] / row["warp2"]["cpu_s"]
                rows.append(row)
                print(_fmt_row(row), flush=True)
    return rows


def make_open3d(scene: Scene):
    """Embree on the same scene, tessellated (None without open3d); records its build time."""
    try:
        import open3d  # noqa: F401  (optional: `pip install open3d`)
    except ImportError:
        return None
    from dronerace.sensors.open3d_caster import Open3DCaster

    t0 = time.perf_counter()
    caster = Open3DCaster(scene, segments=OPEN3D_SEGMENTS)
    caster.build_s = time.perf_counter() - t0
    return caster


def bench_update(args, sync) -> list[dict]:
    """First render (packing included), a scene change of every env, and the frame times around it."""
    rows = []
    n = 64 if args.quick else 1024
    w, h = RESOLUTIONS[-1]
    for level in (1, 4):
        scene, pos, quat = make_world(level, n, 0, args.device)
        other, _, _ = make_world(level, n, 1, args.device)
        cam = DepthCamera(CameraCfg(width=w, height=h))
        live = dataclasses.replace(scene, **{f.name: getattr(scene, f.name).clone() for f in dataclasses.fields(scene) if f.init})
        sync()
        t0 = time.perf_counter()
        cam.render(live, pos, quat)
        sync()
        row = {"level": level, "num_envs": n, "prims_per_env": scene.num_prims,
               "first_render_incl_pack_s": time.perf_counter() - t0,
               "frame_unchanged": timed(lambda: cam.render(live, pos, quat), 0.1, sync)}  # noqa: B023
        all_ids = torch.arange(n, device=pos.device)
        live.assign(all_ids, other)

        def update() -> None:
            live.assign(all_ids, other)  # noqa: B023  (recorded in live.edits: the camera re-packs)
            cam._sync_scene(live)  # noqa: B023  (the update alone, without rendering)

        row["update"] = timed(update, 0.1, sync)
        row["frame_after_update"] = timed(lambda: cam.render(live, pos, quat), 0.1, sync)  # noqa: B023
        cam.close()
        rows.append(row)
        print(row, flush=True)
    return rows


def bench_supersample(args, sync) -> list[dict]:
    """Share of thin-branch pixels (ground truth: 8x finer render) seen at the cpu resolution."""
    rows = []
    w, h = RESOLUTIONS[-1]
    n = 8 if args.quick else 64
    fine_k = 8
    for level in (1, 4):
        scene, pos, quat = make_world(level, n, 2, args.device)
        thin = scene.active & (scene.kind == Kind.CAPSULE) & (scene.size[..., 0] <= THIN_RADIUS)
        only_thin = dataclasses.replace(scene, active=thin, ground_z=torch.full_like(scene.ground_z, -math.inf))
        fine = render_depth(only_thin, pos, quat, CameraCfg(width=w * fine_k, height=h * fine_k))
        truth = fine.reshape(n, 1, h, fine_k, w, fine_k).amin(dim=(3, 5)) < 1.0
        row = {"level": level, "num_envs": n, "width": w, "height": h, "truth_pixels": int(truth.sum()),
               "truth_fraction_of_image": float(truth.float().mean())}
        for k in (1, 2, 4):
            cfg = CameraCfg(width=w, height=h, supersample=k)
            seen = render_depth(only_thin, pos, quat, cfg) < 1.0
            row[f"k{k}"] = {"detected": float((seen & truth).sum() / truth.sum().clamp_min(1)),
                            **_frame_time(cfg, scene, pos, quat, sync)}
        rows.append(row)
        print(row, flush=True)
    return rows


def _frame_time(cfg: CameraCfg, scene: Scene, pos, quat, sync) -> dict:
    """Wall and CPU time of one full-scene frame with a persistent camera."""
    cam = DepthCamera(cfg)
    cam.render(scene, pos, quat)
    t = timed(lambda: cam.render(scene, pos, quat), 0.1, sync)
    cam.close()
    return t


def _fmt_row(r: dict) -> str:
    def cell(k: str, key: str = "mrays_s") -> str:
        return f"{r[k][key]:.3g}" if r.get(k) else "-"

    best = r.get("warp2") or r.get("warp1")
    frames = f"{best['frames_s']:.0f}" if best else "-"
    ratio = f"{r['warp2_over_open3d']:.2f}x" if "warp2_over_open3d" in r else "-"
    ratio_cpu = f"{r['warp_over_open3d_per_cpu_s']:.2f}x" if "warp_over_open3d_per_cpu_s" in r else "-"
    return (f"| L{r['level']} | {r['num_envs']} | {r['width']}x{r['height']} | {cell('warp1')} | "
            f"{cell('warp2')} | {frames} | {cell('warp1', 'mrays_cpu_s')} | {cell('torch')} | {cell('open3d')} | "
            f"{cell('open3d', 'mrays_cpu_s')} | {ratio} | {ratio_cpu} |")


def markdown(payload: dict) -> str:
    m = payload["machine"]
    lines = [
        "## render",
        "",
        f"Depth camera, `benchmarks/render.py{' --quick' if payload['quick'] else ''}`, device "
        f"{m['device']} ({m.get('gpu', m['cpu'])}, {m['cores']} cores), warp {m.get('warp-lang')}, "
        f"{m['date']}. Load average (1/5/15 min) at start {payload['load_avg']}, at end "
        f"{payload['load_avg_end']}{LOADED_NOTE if payload['loaded'] else ''}. Scenes: `random_world(load_level(L))` "
        "(level 1: ~65 active boxes/capsules per env of 72 slots; level 4: ~320 of 336), camera at waypoint 0 "
        "facing waypoint 1. Median wall time per frame of all N envs; Mrays/s = N*W*H / time. torch uses 1 "
        "thread (the oracle too). "
        f"'-' = skipped (estimated > {MAX_CALL_S:g} s per frame, torch oracle only up to {TORCH_MAX_RAYS} rays, "
        f"Open3D only for N <= {OPEN3D_MAX_ENVS}). Open3D: all envs in one Embree RaycastingScene, 400 m "
        f"apart, round kinds as {OPEN3D_SEGMENTS}-gons, build excluded, one cast_rays call on all cores.",
        "",
        "Wall-clock columns are Mrays/s; 'per CPU-s' columns divide by the process CPU time (all its "
        "threads), which other jobs on the machine inflate much less than wall time. Goal on 2 idle cores "
        "(level 1): >= 20 Mrays/s and >= 2x Embree; see docs/camera.md (Performance) for where it stands "
        "and the profile.",
        "",
        "| level | N | W x H | Warp 1 thr | Warp 2 thr | env-frames/s (best Warp) | Warp 1 thr per CPU-s | "
        "torch oracle | Open3D Embree | Embree per CPU-s | Warp 2 thr / Embree (wall) | Warp / Embree (per CPU-s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [_fmt_row(r) for r in payload["throughput"]]
    lines += ["", "Scene changes at the cpu resolution (an update = every env gets a new world and its primitives "
              "are re-packed; cells: wall s (CPU s)); Warp 2 threads:", "",
              "| level | N | prims/env | first render incl. packing s | update s | frame unchanged s | "
              "frame after update s |", "|---|---|---|---|---|---|---|"]
    for r in payload["update"]:
        cells = " | ".join(f"{r[k]['s']:.4f} ({r[k]['cpu_s']:.4f})" for k in ("update", "frame_unchanged",
                                                                              "frame_after_update"))
        lines.append(f"| L{r['level']} | {r['num_envs']} | {r['prims_per_env']} | "
                     f"{r['first_render_incl_pack_s']:.3f} | {cells} |")
    lines += ["", f"Supersampling: share of thin-branch pixels (capsules r <= {THIN_RADIUS} m; truth = any hit "
              "in an 8x finer render) that the cpu-resolution image detects:", "",
              "| level | N | truth px share | k=1 detected | k=2 | k=4 | full-scene frame CPU s, k=1 / 2 / 4 |",
              "|---|---|---|---|---|---|---|"]
    for r in payload["supersample"]:
        cost = " / ".join(f"{r[k]['cpu_s']:.3f}" for k in ("k1", "k2", "k4"))
        found = " | ".join(f"{r[k]['detected']:.2f}" for k in ("k1", "k2", "k4"))
        lines.append(f"| L{r['level']} | {r['num_envs']} | {r['truth_fraction_of_image']:.3f} | {found} | {cost} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes only (validates the script)")
    parser.add_argument("--device", default="cpu", help="cpu or cuda[:i]")
    args = parser.parse_args()
    if args.device == "cuda":
        args.device = "cuda:0"
    # one torch thread: the renderer's torch ops are tiny, and idle OpenMP workers spin and would
    # inflate the CPU-time columns; Warp's parallelism is its own thread split
    torch.set_num_threads(1)
    sync = torch.cuda.synchronize if args.device.startswith("cuda") else (lambda: None)
    load = Path("/proc/loadavg").read_text().split()[:3]
    payload = {"machine": machine_info(args.device), "quick": args.quick, "load_avg": " ".join(load),
               "scenes": "random_world(load_level(1|4))"}
    payload["throughput"] = bench_throughput(args, sync)
    payload["update"] = bench_update(args, sync)
    payload["supersample"] = bench_supersample(args, sync)
    payload["load_avg_end"] = " ".join(Path("/proc/loadavg").read_text().split()[:3])
    one_min = [float(payload[k].split()[0]) for k in ("load_avg", "load_avg_end")]
    payload["loaded"] = max(one_min) > LOADED_ABOVE
    if args.quick:  # validation run: show, do not overwrite the recorded results
        print(markdown(payload))
        return
    print(write_results("render" if args.device == "cpu" else "render_cuda", payload, markdown(payload)))


if __name__ == "__main__":
    main()
