"""Sensors: the depth camera (Warp renderer and a PyTorch reference)."""
