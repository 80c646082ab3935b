"""The world: primitives (Scene), waypoints, track generator, obstacles, levels, track files, collision."""
