# Kebab (paper Fig. test_no_obst a; original geom_kebab): 5 waypoints roughly in a row.
name: kebab
description: "5 waypoints roughly in a row"
suite: [no_obstacles]
waypoints:
  - {position: [-18, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.8, gate: false}
  - {position: [-10, 1, 1.6], rpy_deg: [45, 0, 10], size: 1.6, gate: true}
  - {position: [-1, -1, 1.8], rpy_deg: [0, 0, 0], size: 1.8, gate: true}
  - {position: [9, 1.3, 1.5], rpy_deg: [-30, 10, 20], size: 2, gate: true}
  - {position: [18, -1, 1.5], rpy_deg: [0, 0, 0], size: 2, gate: true}
