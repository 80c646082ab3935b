# Wavy Eight (original wavy_eight): a figure of eight (r = 8 m) whose waypoints change height.
# Obstacles from the original (reference §14.2); the centre cube is placed at the start/finish
# point (0, 0, 2.25); the two hollow cuboids (reference: near (+-1, +-15, 5), yaw 45) are centred on the
# arcs between waypoints 3-4 and 6-7 so that the path threads them (our choices).
name: wavy_eight_obstacles
description: "wavy eight inside wireframes, past poles and through frames"
suite: [obstacles, hard]
waypoints:
  - {position: [0, 0, 2.25], rpy_deg: [0, 0, 0], size: 1.7, gate: false}
  - {position: [8, 0, 3], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [16, 8, 4.5], rpy_deg: [0, 0, 90], size: 1.7, gate: true}
  - {position: [8, 16, 4.5], rpy_deg: [0, 0, 180], size: 1.7, gate: true}
  - {position: [0, 8, 6], rpy_deg: [0, 0, -90], size: 1.7, gate: true}
  - {position: [0, -8, 6], rpy_deg: [0, 0, -90], size: 1.7, gate: true}
  - {position: [-8, -16, 4.5], rpy_deg: [0, 0, -180], size: 1.7, gate: true}
  - {position: [-16, -8, 3], rpy_deg: [0, 0, 90], size: 1.7, gate: true}
  - {position: [-8, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [0, 0, 2.25], rpy_deg: [0, 0, 0], size: 1.7, gate: false}
obstacles:
  - {shape: wireframe, position: [0, 0, 2.25], rpy_deg: [0, 45, 0], size: [5.5, 5.5, 5.5], bar: 0.5}
  - {shape: wireframe, position: [16, 8, 4.5], size: [6, 6, 4], bar: 1}
  - {shape: wireframe, position: [-16, -8, 3], size: [6, 6, 4], bar: 1}
  - {shape: cylinder, position: [16, 11, 4.5], radius: 0.3, length: 3}
  - {shape: cylinder, position: [-16, -11, 3], radius: 0.3, length: 3}
  - {shape: hollow_cuboid, position: [2.34, 13.66, 5.25], rpy_deg: [0, 0, 45], depth: 1, inner: [2, 4], outer: [4, 8]}
  - {shape: hollow_cuboid, position: [-2.34, -13.66, 5.25], rpy_deg: [0, 0, 45], depth: 1, inner: [2, 4], outer: [4, 8]}
