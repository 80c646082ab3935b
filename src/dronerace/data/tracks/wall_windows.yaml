# Windows in walls (structured suite, issue 34): 4 walls across the course, each 12 m wide
# (y in [-6, 6]), 4.5 m tall from the ground and 0.2 m thick, with a gate-sized hole at a
# different place in each; the hole is the 1.5 m gate, whose frame (1.8 m outside) fills it. Each
# wall is 4 boxes round its gate (beside it left and right, below and above it). Built by hand;
# not drawn by the generator and never used in training.
name: wall_windows
description: "4 walls 12 m wide, each with a 1.5 m gate as its only window, the windows offset"
suite: [structured]
ground: 0
waypoints:
  - {position: [-14, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.5, gate: false}
  - {position: [-9, -1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.5}
  - {position: [-1, 2, 2.4], rpy_deg: [0, 0, 0], size: 1.5}
  - {position: [7, -1, 1.2], rpy_deg: [0, 0, 0], size: 1.5}
  - {position: [14, 1.5, 2], rpy_deg: [0, 0, 0], size: 1.5}
obstacles:
  # wall at x = -9: window round the gate at y = -1.5, z = 1.5
  - {shape: box, position: [-9, -4.2, 2.25], size: [0.2, 3.6, 4.5]}
  - {shape: box, position: [-9, 2.7, 2.25], size: [0.2, 6.6, 4.5]}
  - {shape: box, position: [-9, -1.5, 0.3], size: [0.2, 1.8, 0.6]}
  - {shape: box, position: [-9, -1.5, 3.45], size: [0.2, 1.8, 2.1]}
  # wall at x = -1: window round the gate at y = 2, z = 2.4
  - {shape: box, position: [-1, -2.45, 2.25], size: [0.2, 7.1, 4.5]}
  - {shape: box, position: [-1, 4.45, 2.25], size: [0.2, 3.1, 4.5]}
  - {shape: box, position: [-1, 2, 0.75], size: [0.2, 1.8, 1.5]}
  - {shape: box, position: [-1, 2, 3.9], size: [0.2, 1.8, 1.2]}
  # wall at x = 7: window round the gate at y = -1, z = 1.2
  - {shape: box, position: [7, -3.95, 2.25], size: [0.2, 4.1, 4.5]}
  - {shape: box, position: [7, 2.95, 2.25], size: [0.2, 6.1, 4.5]}
  - {shape: box, position: [7, -1, 0.15], size: [0.2, 1.8, 0.3]}
  - {shape: box, position: [7, -1, 3.3], size: [0.2, 1.8, 2.4]}
  # wall at x = 14: window round the gate at y = 1.5, z = 2
  - {shape: box, position: [14, -2.7, 2.25], size: [0.2, 6.6, 4.5]}
  - {shape: box, position: [14, 4.2, 2.25], size: [0.2, 3.6, 4.5]}
  - {shape: box, position: [14, 1.5, 0.55], size: [0.2, 1.8, 1.1]}
  - {shape: box, position: [14, 1.5, 3.7], size: [0.2, 1.8, 1.6]}
