# RMUA-like (hard set), in the spirit of the RoboMaster UAV Challenge 2023 track of the original
# (reference §14.2): 12 waypoints of 1.0 x 1.0 m, 33 obstacles (boxes, 0.6 m wireframe cubes, 0.1 m
# poles). Our own layout: per segment one box beside the line or a small cube on it, and two poles
# to alternate sides. Not the original coordinates.
name: rmua
description: "12 small gates weaving between boxes, poles and small wireframe cubes"
suite: [hard]
ground: 0
waypoints:
  - {position: [-11, -7, 1.5], rpy_deg: [0, 0, 0], size: 1, gate: false}
  - {position: [-6, -7, 1.5], rpy_deg: [0, 0, 0], size: 1, gate: true}
  - {position: [-1, -7, 2.2], rpy_deg: [0, 0, 0], size: 1, gate: true}
  - {position: [4, -6, 1.2], rpy_deg: [0, 0, 20], size: 1, gate: true}
  - {position: [9, -3, 1.8], rpy_deg: [0, 0, 60], size: 1, gate: true}
  - {position: [10, 2, 2.4], rpy_deg: [0, 0, 90], size: 1, gate: true}
  - {position: [7, 6, 1.5], rpy_deg: [0, 0, 150], size: 1, gate: true}
  - {position: [2, 7, 1], rpy_deg: [0, 0, 180], size: 1, gate: true}
  - {position: [-3, 5, 2], rpy_deg: [0, 0, -150], size: 1, gate: true}
  - {position: [-8, 6, 1.6], rpy_deg: [0, 0, 180], size: 1, gate: true}
  - {position: [-11, 2, 2], rpy_deg: [0, 0, -100], size: 1, gate: true}
  - {position: [-10, -3, 1.4], rpy_deg: [0, 0, -60], size: 1, gate: true}
obstacles:
  - {shape: box, position: [-8.5, -7.4, 1], size: [0.6, 1.2, 2]}
  - {shape: cylinder, position: [-9.5, -8.1, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [-7.5, -5.9, 1.5], radius: 0.05, length: 3}
  - {shape: wireframe, position: [-3.5, -7, 1.85], size: [0.6, 0.6, 0.6], bar: 0.05}
  - {shape: cylinder, position: [-4.5, -5.9, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [-2.5, -8.1, 1.5], radius: 0.05, length: 3}
  - {shape: box, position: [1.578, -6.892, 1], rpy_deg: [0, 0, 11.31], size: [0.6, 1.2, 2]}
  - {shape: cylinder, position: [0.716, -7.779, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [2.284, -5.221, 1.5], radius: 0.05, length: 3}
  - {shape: box, position: [6.294, -4.157, 1], rpy_deg: [0, 0, 30.964], size: [0.6, 1.2, 2]}
  - {shape: cylinder, position: [4.934, -4.157, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [8.066, -4.843, 1.5], radius: 0.05, length: 3}
  - {shape: wireframe, position: [9.5, -0.5, 2.1], rpy_deg: [0, 0, 78.69], size: [0.6, 0.6, 0.6], bar: 0.05}
  - {shape: cylinder, position: [10.379, -1.716, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [8.621, 0.716, 1.5], radius: 0.05, length: 3}
  - {shape: box, position: [8.18, 3.76, 1], rpy_deg: [0, 0, 126.87], size: [0.6, 1.2, 2]}
  - {shape: cylinder, position: [8.22, 2.54, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [8.78, 5.46, 1.5], radius: 0.05, length: 3}
  - {shape: box, position: [4.578, 6.892, 1], rpy_deg: [0, 0, 168.69], size: [0.6, 1.2, 2]}
  - {shape: cylinder, position: [5.716, 7.379, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [3.284, 5.621, 1.5], radius: 0.05, length: 3}
  - {shape: wireframe, position: [-0.5, 6, 1.5], rpy_deg: [0, 0, -158.199], size: [0.6, 0.6, 0.6], bar: 0.05}
  - {shape: cylinder, position: [0.909, 5.379, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [-1.909, 6.621, 1.5], radius: 0.05, length: 3}
  - {shape: box, position: [-5.422, 5.892, 1], rpy_deg: [0, 0, 168.69], size: [0.6, 1.2, 2]}
  - {shape: cylinder, position: [-4.284, 6.379, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [-6.716, 4.621, 1.5], radius: 0.05, length: 3}
  - {shape: box, position: [-9.18, 3.76, 1], rpy_deg: [0, 0, -126.87], size: [0.6, 1.2, 2]}
  - {shape: cylinder, position: [-8.02, 4.14, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [-10.98, 3.86, 1.5], radius: 0.05, length: 3}
  - {shape: wireframe, position: [-10.5, -0.5, 1.7], rpy_deg: [0, 0, -78.69], size: [0.6, 0.6, 0.6], bar: 0.05}
  - {shape: cylinder, position: [-11.779, 0.284, 1.5], radius: 0.05, length: 3}
  - {shape: cylinder, position: [-9.221, -1.284, 1.5], radius: 0.05, length: 3}
