"""Frames for the Gymnasium adapters' ``render()``: the chase view beside the depth image, or the depth.

``rgb_array``: the chase view (:class:`dronerace.sensors.chase.ChaseCamera`) of each env (drone red, its next two
gates' centres green), with the env's own depth image (if the camera is on) scaled to the same
height by nearest neighbour, grey (near = bright), to its right. ``depth``: the depth image.
"""

from __future__ import annotations

import numpy as np
import torch

from dronerace.env.racing_env import RacingEnv
from dronerace.errors import DroneraceError
from dronerace.sensors.chase import ChaseCamera, beside_depth, next_gate_marks

RENDER_MODES = ("rgb_array", "depth")
"""The render modes of :class:`RacingGymEnv` and :class:`RacingVectorEnv`."""


def check_render_mode(render_mode: str | None, camera: bool) -> None:
    """Raise a DroneraceError for an unknown mode, or ``depth`` without the camera (``obs.camera``)."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise DroneraceError(f"render_mode must be one of {', '.join(RENDER_MODES)} or None, got {render_mode!r}")
    if render_mode == "depth" and not camera:
        raise DroneraceError("render_mode='depth' needs the depth camera (obs.camera=true, e.g. preset 'cpu')")


@torch.no_grad()
def render_frames(env: RacingEnv, render_mode: str, chase: ChaseCamera | None) -> np.ndarray:
    """Every env's current frame (``chase``: the adapter's chase camera, needed for ``rgb_array``).

    Returns:
        ``rgb_array``: (N, H, W', 3) uint8, W' = chase width + the scaled depth width (0 without camera);
        ``depth``: (N, H_d, W_d) float32 in [0, 1], min(depth / max_depth, 1).
    """
    obs = env.get_observations()
    if render_mode == "depth":
        return obs["depth"][:, 0].cpu().numpy()
    s = env.quad.state
    marks = next_gate_marks(env.world.waypoints.pos_w, env.state.target)
    image = chase.view(env.world.scene, s.pos_w, s.quat_w, marks_w=marks)
    if "depth" in obs.keys():
        image = beside_depth(image, obs["depth"])
    return image.cpu().numpy()
