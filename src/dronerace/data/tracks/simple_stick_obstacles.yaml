# Simple Stick: 5 waypoints on the diagonal from (-18, -18) to (14, 14), 8 m apart per axis, yaw 45 deg.
# Obstacle kinds from the original (reference §14.2); sizes and positions are our choice.
name: simple_stick_obstacles
description: "simple stick with wireframes, a sphere and a wall"
suite: [obstacles]
waypoints:
  - {position: [-18, -18, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: false}
  - {position: [-10, -10, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: true}
  - {position: [-2, -2, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: true}
  - {position: [6, 6, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: true}
  - {position: [14, 14, 1.5], rpy_deg: [0, 0, 45], size: 1.7, gate: true}
obstacles:
  - {shape: wireframe, position: [-14, -14, 1.5], rpy_deg: [0, 0, 45], size: [2, 2, 2], bar: 0.15}
  - {shape: sphere, position: [-6, -6, 1.5], radius: 0.8}
  - {shape: box, position: [2, 2, 1.5], rpy_deg: [0, 0, 45], size: [0.2, 2.5, 2.5]}
  - {shape: wireframe, position: [10, 10, 1.8], rpy_deg: [30, 0, 20], size: [1.2, 1.2, 1.2], bar: 0.1}
