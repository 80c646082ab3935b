# Simple Stick: 5 waypoints on the diagonal from (-18, -18) to (14, 14), 8 m apart per axis, yaw 45 deg.
name: simple_stick
description: "5 waypoints on a diagonal line"
suite: [no_obstacles]
waypoints:
  - {position: [-18, -18, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: false}
  - {position: [-10, -10, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: true}
  - {position: [-2, -2, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: true}
  - {position: [6, 6, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: true}
  - {position: [14, 14, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: true}
