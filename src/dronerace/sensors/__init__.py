"""Sensors: the depth camera (Warp renderer and a PyTorch reference)."""

from dronerace.sensors.camera import DepthCamera, render_depth
from dronerace.sensors.config import Backend, CameraCfg
from dronerace.sensors.pinhole import camera_pose_w, sample_mounts

__all__ = ["Backend", "CameraCfg", "DepthCamera", "camera_pose_w", "render_depth", "sample_mounts"]
