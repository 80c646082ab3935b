# Kebab (paper Fig. test_no_obst a; original geom_kebab): 5 waypoints roughly in a row.
# Obstacle kinds and sizes follow the original (reference §14.2); the exact positions are our
# choice. Angles are degrees: the original gave some in radians by mistake (reference §16.15).
name: kebab_obstacles
description: "kebab with cylinders, boxes, wireframe cubes and spheres on its segments"
suite: [obstacles]
waypoints:
  - {position: [-18, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: false}
  - {position: [-10, 1, 1.6], rpy_deg: [45, 0, 10], size: 1.6, gate: true}
  - {position: [-1, -1, 1.8], rpy_deg: [0, 0, 0], size: 1.8, gate: true}
  - {position: [9, 1.3, 1.5], rpy_deg: [-30, 10, 20], size: 2, gate: true}
  - {position: [18, -1, 1.5], rpy_deg: [0, 0, 0], size: 2, gate: true}
obstacles:
  - {shape: cylinder, position: [-15, 0.3, 1.5], radius: 0.3, length: 2}
  - {shape: cylinder, position: [-13.8, 0.9, 1.8], rpy_deg: [90, 0, 20], radius: 0.3, length: 3}
  - {shape: cylinder, position: [-13, -0.3, 1.3], rpy_deg: [45, 0, 0], radius: 0.3, length: 1.5}
  - {shape: box, position: [-6, 0.4, 1.6], size: [1, 1, 1]}
  - {shape: box, position: [-5.2, -0.9, 1.5], rpy_deg: [0, 0, 20], size: [0.3, 2, 3]}
  - {shape: box, position: [-4.5, 1.3, 2], rpy_deg: [0, 0, -30], size: [0.3, 2, 2]}
  - {shape: box, position: [-4, -0.2, 0.6], size: [0.6, 1.2, 0.9]}
  - {shape: wireframe, position: [3.5, -0.3, 1.7], rpy_deg: [0, 0, 45], size: [1.3, 1.3, 1.3], bar: 0.1}
  - {shape: wireframe, position: [4.5, 0.6, 1.6], rpy_deg: [0, 20, 10], size: [2.5, 2.5, 2.5], bar: 0.15}
  - {shape: sphere, position: [13, 0.4, 1.5], radius: 1}
  - {shape: sphere, position: [14, -1, 2.6], radius: 0.6}
  - {shape: sphere, position: [13.6, 1.2, 0.4], radius: 0.8}
