"""Memory estimates of an env batch, checked before anything is allocated.

A batch of N envs holds per env the scene's primitives, the physics and observation buffers and,
with the camera, the depth images; an evaluation also records every env step until the last
episode ends, and a training run stores one rollout of every env. Asking for more than the
machine has used to end in an allocation traceback minutes in (``eval --track T --episodes
10000`` on a large track, a vector env or a training run of 1,048,576 envs); these estimates
refuse it up front with the size and the limit (the machine's RAM, or less where the process runs
under ``ulimit -v`` or in a container with a memory limit). They are upper bounds measured on the
CPU (peak RSS of ``RacingEnv`` builds and steps; an evaluation counted as if every episode ran
to its time limit), not exact. A training run's estimate, its env batch and one rollout, is
:func:`dronerace.learn.train.train_bytes`.
"""

from __future__ import annotations

import os
import resource
from pathlib import Path

import torch

from dronerace.env.config import EnvCfg, Mode
from dronerace.errors import DroneraceError
from dronerace.sim.device import resolve_device

MEMORY_FRACTION = 0.75
"""Share of the machine's RAM (and of a GPU's memory) one env batch may plan to use."""
BYTES_PER_ENV = 16 * 2**10
"""Per env, without primitives or camera: state, physics, observation and reward buffers (measured:
about 12 KB per env on the state preset)."""
BYTES_PER_PRIM = 200
"""Per env and scene primitive: the scene tensors (61 B), the renderer's packed copy and the
collision queries' temporaries (measured: about 170 B)."""
BYTES_PER_PIXEL = 16
"""Per env and rendered (supersampled) depth pixel: the ray directions, hits and the image."""


def machine_memory() -> int:
    """Bytes of RAM of this machine (``os.sysconf``, else ``/proc/meminfo``; 0 if neither tells)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


def process_headroom() -> tuple[int, str]:
    """Bytes this process may still allocate under its own limits, and which limit that is: its
    address-space limit (``ulimit -v``, RLIMIT_AS) less its current address space, or its cgroup's
    ``memory.max`` (a container's limit) less ``memory.current``, whichever is smaller; (0, "") when
    neither is set."""
    found: list[tuple[int, str]] = []
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        found.append((max(soft - _status_bytes("VmSize"), 0), "address-space limit (ulimit -v)"))
    try:
        group = Path("/proc/self/cgroup").read_text().splitlines()[0].split("::", 1)[1]
        folder = Path("/sys/fs/cgroup") / group.lstrip("/")
        top = (folder / "memory.max").read_text().strip()
        if top != "max":
            used = int((folder / "memory.current").read_text())
            found.append((max(int(top) - used, 0), "container's memory limit (cgroup memory.max)"))
    except (OSError, IndexError, ValueError):
        pass
    return min(found) if found else (0, "")


def _status_bytes(field: str) -> int:
    """A ``/proc/self/status`` size field (``VmSize``, ``VmRSS``) in bytes; 0 when unknown."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith(f"{field}:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


def memory_limit(device: str | torch.device) -> tuple[int, str]:
    """The bytes one env batch may plan to use and where the limit comes from (for messages): a
    :data:`MEMORY_FRACTION` of the RAM, of what the process's own limits leave it
    (:func:`process_headroom`) and of the GPU's memory for a CUDA device (the env's tensors and an
    evaluation's record live there), the smallest of these. 0 = unknown (no check)."""
    limit, source = 0, "unknown"
    ram = machine_memory()
    if ram:
        limit, source = int(MEMORY_FRACTION * ram), f"{MEMORY_FRACTION:.0%} of this machine's {gib(ram)} of RAM"
    headroom, which = process_headroom()
    if headroom and (not limit or MEMORY_FRACTION * headroom < limit):
        limit = int(MEMORY_FRACTION * headroom)
        source = f"{MEMORY_FRACTION:.0%} of the {gib(headroom)} this process's {which} leaves"
    dev = resolve_device(device)  # a clear error for a bad device string, before anything is allocated
    if dev.type == "cuda":
        total = torch.cuda.get_device_properties(dev).total_memory
        if not limit or MEMORY_FRACTION * total < limit:
            limit, source = int(MEMORY_FRACTION * total), f"{MEMORY_FRACTION:.0%} of the GPU's {gib(total)}"
    return limit, source


def scene_prims(cfg: EnvCfg) -> int:
    """Primitives per env of the scenes ``cfg`` builds (a track file's gate bars and obstacles, or the
    random worlds' slots); loads the track file of track mode."""
    if cfg.episode.mode == Mode.TRACK:
        from dronerace.env.randomize import flown_track

        return len(flown_track(cfg).part_labels())
    from dronerace.world.obstacles import num_prims

    return num_prims(cfg.world.obstacles, cfg.world.generator.num_waypoints, cfg.world.generator.kinds)


def env_bytes(cfg: EnvCfg, num_envs: int, prims: int) -> int:
    """Estimated bytes of a :class:`~dronerace.env.racing_env.RacingEnv` of ``num_envs`` envs with
    ``prims`` primitives per env."""
    per_env = BYTES_PER_ENV + BYTES_PER_PRIM * prims
    if cfg.obs.camera:
        cam = cfg.camera
        per_env += BYTES_PER_PIXEL * cam.width * cam.height * cam.supersample ** 2
    return num_envs * per_env


def record_bytes(substeps: int, num_envs: int, steps: int, replayed: int = 0, depth_px: int = 0) -> int:
    """Estimated peak bytes of an evaluation's record of ``steps`` env steps of ``num_envs`` envs
    (``dronerace.evaluate.recording``): per env step 40 B per substep + 61 B, held twice while it is
    stacked, then the per-substep samples and the held positions of the metrics (about 60 B per
    substep); ``replayed`` envs also keep their actions and ``depth_px`` depth bytes per step."""
    per_step = 2 * (40 * substeps + 61) + 60 * substeps
    return num_envs * steps * per_step + replayed * steps * 2 * (16 + depth_px)


def check_memory(need: int, what: str, device: str | torch.device, hint: str) -> None:
    """Refuse a batch whose estimate ``need`` exceeds :func:`memory_limit`.

    Raises:
        DroneraceError: naming ``what``, the estimate, the limit and its source, and ``hint``.
    """
    limit, source = memory_limit(device)
    if limit and need > limit:
        raise DroneraceError(f"{what} needs about {gib(need)} of memory, more than the limit of {gib(limit)} "
                             f"({source}); {hint}")


def gib(n: int | float) -> str:
    """Bytes as ``1.5 GiB`` (or MiB below 1 GiB)."""
    return f"{n / 2**30:.1f} GiB" if n >= 2**30 else f"{n / 2**20:.0f} MiB"
