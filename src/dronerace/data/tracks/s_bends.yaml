# S-bends through walls (structured suite, issue 34): 5 gates of 1.7 m alternating 1.5 m either
# side of the x-axis, 7 m apart along it. Midway between consecutive gates a wall (0.2 m thick,
# 3.5 m tall, standing on the ground) reaches from the next gate's side 0.5 m past the straight
# line, so the drone holds its side past the wall and then bends across to the gate. Built by
# hand; not drawn by the generator and never used in training.
name: s_bends
description: "5 gates alternating sides; a wall from the next gate's side blocks each straight line"
suite: [structured]
ground: 0
waypoints:
  - {position: [-17, 1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: false}
  - {position: [-13, 1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [-6, -1.5, 1.8], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [1, 1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [8, -1.5, 1.8], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [15, 1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
obstacles:  # walls over y in [-4.5, 0.5] (next gate at y = -1.5) or [-0.5, 4.5] (next gate at +1.5)
  - {shape: box, position: [-9.5, -2, 1.75], size: [0.2, 5, 3.5]}
  - {shape: box, position: [-2.5, 2, 1.75], size: [0.2, 5, 3.5]}
  - {shape: box, position: [4.5, -2, 1.75], size: [0.2, 5, 3.5]}
  - {shape: box, position: [11.5, 2, 1.75], size: [0.2, 5, 3.5]}
