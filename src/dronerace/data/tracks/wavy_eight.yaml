# Wavy Eight (original wavy_eight): a figure of eight (r = 8 m) whose waypoints change height.
name: wavy_eight
description: "figure of eight with changing heights"
suite: [no_obstacles]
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
