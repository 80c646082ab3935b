# Turns (original turns): an S of 11 waypoints, gates 1.7 m, z = 1.5.
name: turns
description: "11 waypoints on a big letter S"
suite: [no_obstacles]
waypoints:
  - {position: [-10, -15, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: false}
  - {position: [0, -15, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [10, -15, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [15, -7.5, 1.5], rpy_deg: [0, 0, 90], size: 1.7, gate: true}
  - {position: [10, 0, 1.5], rpy_deg: [0, 0, 180], size: 1.7, gate: true}
  - {position: [0, 0, 1.5], rpy_deg: [0, 0, 180], size: 1.7, gate: true}
  - {position: [-10, 0, 1.5], rpy_deg: [0, 0, 180], size: 1.7, gate: true}
  - {position: [-15, 7.5, 1.5], rpy_deg: [0, 0, 90], size: 1.7, gate: true}
  - {position: [-10, 15, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [0, 15, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
  - {position: [10, 15, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: true}
