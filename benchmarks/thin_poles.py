"""Thin poles in the policy's depth input: how often a 0.1 m / 0.2 m pole shows, per sampling method.

Each frame is one env: a vertical cylinder (diameter 0.1 or 0.2 m, ``POLE_LENGTH_M`` tall, standing
on the ground) at a horizontal distance of 2, 4, 6 or 8 m from the camera centre, through a
uniformly random point of the image (so always inside the field of view), seen by the shipped
policy's camera (``policies/shipped.config.yaml``: 16x9 px, 90 deg HFOV, 30 +- 5 deg up-tilt,
mount jitter, 20 m range) from a random drone attitude (three regimes, ``ATTITUDES``) at a random
height above the ground.

Candidates: the camera renders at k x 16 by k x 9 (``supersample = k``; k = 1 is a direct 16x9
render) and pools each k x k block to one input pixel, by min (what ``supersample`` does: the
nearest sub-ray) or by mean. The previous release's input is k = 2, min; the shipped chain's (since
2026-12-25) k = 4, min. A re-run reads the shipped config of its day.

A pole *shows* in a frame if at least one input pixel is at least ``MARGIN_M`` nearer than the same
pixel of the pole-free render (same camera, same ground). It is *read at its depth* if, in
addition, that pixel's depth lies within ``MARGIN_M`` of the nearest depth at which the pixel's
sub-rays see the pole. Both are counted per frame; the frames are the same for every candidate.

Render cost: ms per frame of all ``COST_ENVS`` envs of the shipped env's worlds
(``random_world(shipped env.world)``: level-4 segments with per-env obstacle density), each camera
at waypoint 0 facing waypoint 1, Warp with the shipped ``cpu_threads`` (1) and 1 torch thread.

    .venv/bin/python benchmarks/thin_poles.py [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
from pathlib import Path

import torch
from _common import machine_info, median_time, write_results
from torch import Tensor

from dronerace.cfg import data_path, load_yaml, update
from dronerace.env.config import EnvCfg
from dronerace.sensors.camera import DepthCamera, render_depth
from dronerace.sensors.config import CameraCfg
from dronerace.sensors.pinhole import camera_pose_w, focal_px, sample_mounts
from dronerace.sim.frames import quat_from_euler, quat_rotate, rot_z
from dronerace.world.levels import random_world
from dronerace.world.scene import Kind, Scene

SHIPPED_CONFIG = data_path("policies", "shipped.config.yaml")
DIAMETERS_M = (0.1, 0.2)
DISTANCES_M = (2.0, 4.0, 6.0, 8.0)
"""Horizontal distance camera centre -> pole axis [m]."""
SUPERSAMPLES = (1, 2, 3, 4, 5, 6)
POOLINGS = ("min", "mean")
MARGIN_M = 0.5
"""A pole shows where the input reads at least this much nearer than without it [m] (see docs/camera.md)."""
POLE_LENGTH_M = 10.0
"""Pole height above the ground [m] (the world's trees are ~9 m tall)."""
CAM_HEIGHT_M = (1.0, 3.0)
"""Uniform range of the drone's height above the ground [m]."""
ATTITUDES = {
    "hover": {"roll_deg": (0.0, 0.0), "pitch_deg": (0.0, 0.0)},
    "cruise": {"roll_deg": (0.0, 0.0), "pitch_deg": (30.0, 30.0)},
    "manoeuvre": {"roll_deg": (-30.0, 30.0), "pitch_deg": (-15.0, 30.0)},
}
"""Drone attitude ranges (uniform; FLU body, pitch > 0 = nose down); yaw is uniform in [-pi, pi).

*hover*: level body, the optical axis 30 +- 5 deg up; vertical lines converge to a point 1.7 f above
the image centre, so an off-centre pole slants across columns. *cruise*: nose down by the nominal
tilt, as in fast forward flight: the optical axis is level (+- the tilt jitter), a vertical pole
runs along one column: the worst case for a vertical pole. *manoeuvre*: any of roll +-30 deg,
pitch -15 (nose up) to 30 deg."""
REQUIRED_SHARE = 0.95
REQUIRED_DIAMETER_M = 0.1
REQUIRED_DISTANCE_M = 4.0
FRAMES = 2000
QUICK_FRAMES = 100
BATCH = 500
"""Frames rendered per call."""
COST_ENVS = 256
SEED = 34


def shipped_env_cfg() -> EnvCfg:
    """The shipped policy's env config (camera and worlds)."""
    return update(EnvCfg(), load_yaml(SHIPPED_CONFIG)["env"], str(SHIPPED_CONFIG))


def pole_frames(cam: CameraCfg, n: int, diameter: float, distance: float, attitude: dict,
                gen: torch.Generator) -> tuple[Scene, Tensor, Tensor]:
    """``n`` one-pole scenes (ground at z = 0) and their camera poses.

    The drone stands at (0, 0, h) with a random attitude and mount; the pole's axis passes through
    the world point seen at a uniformly random image point at horizontal ``distance`` [m]. Draws
    whose point lies below the ground or above the pole's top are drawn again.

    Returns:
        scene (n envs, one cylinder each), cam_pos_w (n, 3) m, cam_quat_w (n, 4) camera -> world.
    """
    focal = focal_px(cam.width, cam.hfov_deg)
    pos = torch.empty(n, 3)
    quat = torch.empty(n, 4)
    axis_xy = torch.empty(n, 2)
    todo = torch.arange(n)
    while todo.numel():
        m = todo.numel()
        u = torch.rand(m, 6, generator=gen)
        (r_lo, r_hi), (p_lo, p_hi) = attitude["roll_deg"], attitude["pitch_deg"]
        roll = torch.deg2rad(r_lo + (r_hi - r_lo) * u[:, 0])
        pitch = torch.deg2rad(p_lo + (p_hi - p_lo) * u[:, 1])
        yaw = math.pi * (2 * u[:, 2] - 1)
        drone_pos = torch.zeros(m, 3)
        drone_pos[:, 2] = CAM_HEIGHT_M[0] + (CAM_HEIGHT_M[1] - CAM_HEIGHT_M[0]) * u[:, 3]
        mount_pos, tilt = sample_mounts(cam, m, gen)
        p, q = camera_pose_w(drone_pos, quat_from_euler(roll, pitch, yaw), mount_pos, tilt)
        ray_c = torch.stack((torch.ones(m), (0.5 - u[:, 4]) * cam.width / focal,
                             (0.5 - u[:, 5]) * cam.height / focal), dim=-1)  # camera frame (FLU)
        ray_w = quat_rotate(q, ray_c)
        t = distance / ray_w[:, :2].norm(dim=-1).clamp_min(1e-6)
        point = p + t.unsqueeze(-1) * ray_w
        ok = (point[:, 2] > 0.0) & (point[:, 2] < POLE_LENGTH_M)
        ids = todo[ok]
        pos[ids], quat[ids], axis_xy[ids] = p[ok], q[ok], point[ok, :2]
        todo = todo[~ok]
    scene = Scene.empty(n, 1)
    scene.kind[:] = int(Kind.CYLINDER)
    scene.pos_w[:, 0, :2] = axis_xy
    scene.pos_w[:, 0, 2] = 0.5 * POLE_LENGTH_M
    scene.size[:, 0] = torch.tensor([0.5 * diameter, 0.5 * POLE_LENGTH_M, 0.0])
    scene.active[:] = True
    scene.ground_z[:] = 0.0
    return scene, pos, quat


def pool(fine: Tensor, k: int, how: str) -> Tensor:
    """(N, 1, kH, kW) -> (N, 1, H, W): min or mean over each k x k block."""
    n, _, kh, kw = fine.shape
    blocks = fine.reshape(n, 1, kh // k, k, kw // k, k)
    return blocks.amin(dim=(3, 5)) if how == "min" else blocks.mean(dim=(3, 5))


def visibility(scene: Scene, pos: Tensor, quat: Tensor, cam: CameraCfg) -> dict[str, dict[str, Tensor]]:
    """Per candidate (``k{k}_{pooling}``): (N,) bool ``shows`` and ``at_depth`` of each frame."""
    free = dataclasses.replace(scene, active=torch.zeros_like(scene.active))
    margin = MARGIN_M / cam.max_depth
    out = {}
    for k in SUPERSAMPLES:
        fine_cfg = dataclasses.replace(cam, width=cam.width * k, height=cam.height * k, supersample=1)
        with_pole = render_depth(scene, pos, quat, fine_cfg)
        without = render_depth(free, pos, quat, fine_cfg)
        # the nearest depth at which each input pixel's sub-rays see the pole (inf where none does)
        pole_near = pool(torch.where(with_pole < without, with_pole, torch.inf), k, "min")
        for how in POOLINGS if k > 1 else POOLINGS[:1]:
            inp, ref = pool(with_pole, k, how), pool(without, k, how)
            shows_px = inp <= ref - margin
            at_depth_px = shows_px & ((inp - pole_near).abs() <= margin)
            out[f"k{k}_{how}"] = {"shows": shows_px.flatten(1).any(1), "at_depth": at_depth_px.flatten(1).any(1)}
    return out


def bench_visibility(cam: CameraCfg, frames: int) -> list[dict]:
    """Share of frames where the pole shows, per attitude regime, diameter, distance and candidate."""
    rows = []
    for a_i, (regime, attitude) in enumerate(ATTITUDES.items()):
        for d_i, diameter in enumerate(DIAMETERS_M):
            for s_i, distance in enumerate(DISTANCES_M):
                gen = torch.Generator().manual_seed(SEED + 100 * a_i + 10 * d_i + s_i)
                counts: dict[str, dict[str, int]] = {}
                for start in range(0, frames, BATCH):
                    batch = pole_frames(cam, min(BATCH, frames - start), diameter, distance, attitude, gen)
                    for name, res in visibility(*batch, cam).items():
                        c = counts.setdefault(name, {"shows": 0, "at_depth": 0})
                        for key in c:
                            c[key] += int(res[key].sum())
                row = {"attitude": regime, "diameter_m": diameter, "distance_m": distance, "frames": frames,
                       "methods": {name: {key: v / frames for key, v in c.items()} for name, c in counts.items()}}
                rows.append(row)
                print(regime, diameter, distance,
                      {name: round(m["shows"], 3) for name, m in row["methods"].items()}, flush=True)
    return rows


def bench_cost(env: EnvCfg, quick: bool) -> list[dict]:
    """Wall and process-CPU ms per frame of ``COST_ENVS`` shipped-env worlds, per supersampling k.

    Min and mean pooling differ by one pooling op on the (N, 1, 9k, 16k) image; timed is the
    camera's own (min) path.
    """
    n = 16 if quick else COST_ENVS
    world = random_world(env.world, n, torch.Generator().manual_seed(SEED), "cpu")
    wp = world.waypoints.pos_w
    delta = wp[:, 1] - wp[:, 0]
    mount_pos, tilt = sample_mounts(env.camera, n, torch.Generator().manual_seed(SEED))
    pos, quat = camera_pose_w(wp[:, 0], rot_z(torch.atan2(delta[:, 1], delta[:, 0])), mount_pos, tilt)
    rows = []
    for k in SUPERSAMPLES:
        camera = DepthCamera(dataclasses.replace(env.camera, supersample=k))
        camera.render(world.scene, pos, quat)  # pack the scene outside the timing
        c0 = time.process_time()
        repeats = 3 if quick else 7
        wall = median_time(lambda: camera.render(world.scene, pos, quat), repeats)  # noqa: B023
        cpu = (time.process_time() - c0) / (repeats + 1)
        camera.close()
        rows.append({"supersample": k, "num_envs": n, "rays_per_env": env.camera.width * env.camera.height * k * k,
                     "ms": 1e3 * wall, "cpu_ms": 1e3 * cpu})
        print(rows[-1], flush=True)
    return rows


def _load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def _regimes() -> str:
    """The attitude regimes in words (uniform ranges)."""
    def rng(lo: float, hi: float) -> str:
        return f"{lo:g}" if lo == hi else f"U({lo:g}, {hi:g})"
    return ", ".join(f"*{name}* (roll {rng(*a['roll_deg'])}, pitch {rng(*a['pitch_deg'])} deg)"
                     for name, a in ATTITUDES.items())


def _method(name: str) -> tuple[int, str]:
    """``"k4_min"`` -> (4, "min")."""
    k, how = name[1:].split("_")
    return int(k), how


def _label(name: str) -> str:
    k, how = _method(name)
    return "direct (k = 1)" if k == 1 else f"k = {k}, {how}-pool"


def markdown(payload: dict) -> str:
    m, cam = payload["machine"], payload["camera"]
    shipped = f"k{cam['supersample']}_min"
    cost = {r["supersample"]: r for r in payload["cost"]}
    lines = [
        "## thin_poles",
        "",
        f"`benchmarks/thin_poles.py{' --quick' if payload['quick'] else ''}`: share of frames in which a vertical "
        f"pole shows in the policy's {cam['width']}x{cam['height']} depth input (an input pixel at least "
        f"{MARGIN_M:g} m nearer than without the pole), {payload['frames']} frames per cell, seed {SEED}. "
        f"Camera: the shipped policy's ({cam['hfov_deg']:g} deg HFOV, tilt {cam['tilt_deg']:g} +- "
        f"{cam['tilt_range_deg']:g} deg, mount jitter, {cam['max_depth']:g} m range); pole {POLE_LENGTH_M:g} m "
        f"tall on the ground, at the given horizontal distance through a uniformly random image point; drone "
        f"{CAM_HEIGHT_M[0]:g}-{CAM_HEIGHT_M[1]:g} m above the ground, any yaw; attitudes {_regimes()} "
        "(FLU, pitch > 0 = nose down; *cruise* levels the optical axis, so a pole runs along a column). "
        f"k = render at k x {cam['width']} by k x {cam['height']}, pool k x k blocks; the input of the policy "
        f"shipped when this ran (payload date) is `supersample: {cam['supersample']}` (min-pool, marked \\*; the "
        "structured chain shipped since 2026-12-25 renders k = 4). Requirement: >= {REQUIRED_SHARE:.0%} "
        f"for the {REQUIRED_DIAMETER_M:g} m pole at {REQUIRED_DISTANCE_M:g} m, in every attitude regime.",
        "",
        f"Render cost: ms per frame of {payload['cost'][0]['num_envs']} envs of the then shipped env's worlds (level-4 "
        f"segments, per-env obstacle density), Warp {cam['cpu_threads']} thread, torch "
        f"{m['torch_threads']} thread, wall (process CPU), timed on the camera's own min-pool path (a mean pool is "
        f"one op on the same image: a k costs the same with either). {m['cpu']}, {m['cores']} cores, "
        f"torch {m['torch']}, warp {m.get('warp-lang')}, {m['date']}; load average (1/5/15 min) "
        f"{payload['load_avg']} at the start, {payload['load_avg_end']} at the end (other agents' jobs share "
        "the 2 cores).",
        "",
    ]
    head = " | ".join(f"{d:g} m @ {s:g} m" for d in DIAMETERS_M for s in DISTANCES_M)
    for regime in ATTITUDES:
        rows = {(r["diameter_m"], r["distance_m"]): r["methods"] for r in payload["visibility"]
                if r["attitude"] == regime}
        lines += [f"Attitude *{regime}*, % of frames shown (diameter @ distance):", "",
                  f"| method | {head} | ms per frame (CPU) |",
                  "|---|" + "---|" * (len(DIAMETERS_M) * len(DISTANCES_M) + 1)]
        for name in next(iter(rows.values())):
            k = _method(name)[0]
            cells = " | ".join(f"{100 * rows[(d, s)][name]['shows']:.1f}" for d in DIAMETERS_M for s in DISTANCES_M)
            mark = " \\*" if name == shipped else ""
            lines.append(f"| {_label(name)}{mark} | {cells} | {cost[k]['ms']:.1f} ({cost[k]['cpu_ms']:.1f}) |")
        lines.append("")
    lines += [f"Read at its depth (the pixel also within {MARGIN_M:g} m of the pole's nearest depth in it), "
              f"{REQUIRED_DIAMETER_M:g} m pole at {REQUIRED_DISTANCE_M:g} m, % of frames "
              f"({' / '.join(ATTITUDES)}):", "",
              "| method | shown | read at its depth |", "|---|---|---|"]
    req = {r["attitude"]: r["methods"] for r in payload["visibility"]
           if r["diameter_m"] == REQUIRED_DIAMETER_M and r["distance_m"] == REQUIRED_DISTANCE_M}
    for name in next(iter(req.values())):
        cell = {key: " / ".join(f"{100 * req[a][name][key]:.1f}" for a in ATTITUDES)
                for key in ("shows", "at_depth")}
        lines.append(f"| {_label(name)} | {cell['shows']} | {cell['at_depth']} |")
    lines += ["", f"Meets the requirement: {', '.join(_label(n) for n in payload['meets']) or 'none'}; "
              f"chosen: {_label(payload['chosen']) if payload['chosen'] else 'none'}."]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_FRAMES} frames per case (validates the script)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    env = shipped_env_cfg()
    payload = {"machine": machine_info(), "quick": args.quick, "load_avg": _load(),
               "frames": QUICK_FRAMES if args.quick else FRAMES,
               "camera": {**dataclasses.asdict(env.camera), "backend": env.camera.backend.value},
               "margin_m": MARGIN_M, "pole_length_m": POLE_LENGTH_M, "cam_height_m": CAM_HEIGHT_M,
               "attitudes": ATTITUDES}
    payload["visibility"] = bench_visibility(env.camera, payload["frames"])
    payload["cost"] = bench_cost(env, args.quick)
    payload["load_avg_end"] = _load()
    req = [r["methods"] for r in payload["visibility"]
           if r["diameter_m"] == REQUIRED_DIAMETER_M and r["distance_m"] == REQUIRED_DISTANCE_M]
    payload["meets"] = [name for name in req[0] if all(m[name]["shows"] >= REQUIRED_SHARE for m in req)]
    # the cheapest that meets it (process CPU time: other jobs inflate it less than wall time); at equal
    # cost (min vs mean pooling of one k) the one that reads the pole at its depth more often
    cost = {f"k{r['supersample']}_{how}": r["cpu_ms"] for r in payload["cost"] for how in POOLINGS}
    payload["chosen"] = min(payload["meets"], key=lambda name: (cost[name], -min(m[name]["at_depth"] for m in req)),
                            default=None)
    if args.quick:  # validation run: show, do not overwrite the recorded results
        print(markdown(payload))
        return
    print(write_results("thin_poles", payload, markdown(payload)))


if __name__ == "__main__":
    main()
