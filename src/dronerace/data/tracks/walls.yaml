# Walls (hard set): 8 waypoints 3-4 m apart, gates 1.7 m, 6 thin 2 x 2 m walls (reference §14.2).
# Our own layout in that spirit, not the original coordinates.
name: walls
description: "8 waypoints 3.5 m apart; thin 2 x 2 m walls block the straight line after waypoints 1-6"
suite: [hard]
ground: 0
waypoints:
  - {position: [-14, -1, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: false}
  - {position: [-10.5, 1, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [-7, -1, 1.9], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [-3.5, 1, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [0, -1, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [3.5, 1, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [7, -1, 1.9], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [10.5, 1, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
obstacles:
  - {shape: box, position: [-8.75, 0.6, 1.5], size: [0.1, 2, 2]}
  - {shape: box, position: [-5.25, -0.6, 1.5], size: [0.1, 2, 2]}
  - {shape: box, position: [-1.75, 0.6, 1.5], size: [0.1, 2, 2]}
  - {shape: box, position: [1.75, -0.6, 1.5], size: [0.1, 2, 2]}
  - {shape: box, position: [5.25, 0.6, 1.5], size: [0.1, 2, 2]}
  - {shape: box, position: [8.75, -0.6, 1.5], size: [0.1, 2, 2]}
