# Circle (original planar_circle): 9 waypoints on a 15 m circle at z = 1.5, flown clockwise.
name: circle
description: "9 waypoints on a circle of radius 15 m"
suite: [no_obstacles]
waypoints:
  - {position: [0, 15, 1.5], rpy_deg: [0, 0, 0], size: 1.75, gate: false}
  - {position: [10.61, 10.61, 1.5], rpy_deg: [0, 0, -45], size: 1.75, gate: true}
  - {position: [15, 0, 1.5], rpy_deg: [0, 0, -90], size: 1.7, gate: true}
  - {position: [10.61, -10.61, 1.5], rpy_deg: [0, 0, -135], size: 1.75, gate: true}
  - {position: [0, -15, 1.5], rpy_deg: [0, 0, -180], size: 1.75, gate: true}
  - {position: [-10.61, -10.61, 1.5], rpy_deg: [0, 0, -225], size: 1.75, gate: true}
  - {position: [-15, -0, 1.5], rpy_deg: [0, 0, -270], size: 1.75, gate: true}
  - {position: [-10.61, 10.61, 1.5], rpy_deg: [0, 0, -315], size: 1.75, gate: true}
  - {position: [-0, 15, 1.5], rpy_deg: [0, 0, 0], size: 1.75, gate: true}
