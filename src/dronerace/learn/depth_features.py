"""``FlatDepth``: a low-resolution depth image fed straight to the policy MLP, with no encoder.

The cheap alternative to the DCE (docs/recipes.md): at 16x9 pixels the whole image is 144 numbers,
so the policy reads it directly, as Aerial Gym's lidar task reads a 16x20 range image and DiffAero
a 16x9 depth image. Each pixel becomes a *nearness* ``min(1, near / d)`` with d the metric depth,
so that close surfaces (the ones that end an episode) get the resolution and the far clip reads
``near / max_depth`` (0.025 at 0.5 m / 20 m).
"""

from __future__ import annotations

from torch import Tensor, nn

FLAT = "flat"
"""``encoder.kind`` value of this feature map, and its checkpoint tag."""


class FlatDepth(nn.Module):
    """(N, 1, H, W) normalized depth -> (N, H * W) nearness in (0, 1]; no parameters."""

    def __init__(self, height: int, width: int, max_depth: float, near: float) -> None:
        """Args:
            height, width: px, the camera resolution this map accepts.
            max_depth: m, the camera's normalization (pixel = depth / max_depth).
            near: m, distance at and below which nearness is 1.
        """
        super().__init__()
        self.resolution = (int(height), int(width))
        self.max_depth = float(max_depth)
        self.near = float(near)

    @property
    def out_dim(self) -> int:
        """Features per image (H * W)."""
        return self.resolution[0] * self.resolution[1]

    def forward(self, depth: Tensor) -> Tensor:
        """depth: (N, 1, H, W) in [0, 1]. Returns (N, H * W) nearness, row-major from the top-left pixel."""
        metric = depth.flatten(1) * self.max_depth
        return (self.near / metric.clamp_min(self.near)).clamp(max=1.0)

    def spec(self) -> dict:
        """What a checkpoint stores to rebuild this map."""
        return {"kind": FLAT, "resolution": list(self.resolution), "max_depth": self.max_depth, "near": self.near}

    @staticmethod
    def from_spec(spec: dict) -> FlatDepth:
        """Inverse of :meth:`spec`."""
        return FlatDepth(*spec["resolution"], max_depth=spec["max_depth"], near=spec["near"])
