# Circle (original planar_circle): 9 waypoints on a 15 m circle at z = 1.5, flown clockwise.
# Slab sizes and angles from the original (reference §14.2); their centre heights are our choice.
name: circle_obstacles
description: "circle crossed by three long slabs through its centre"
suite: [obstacles]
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
obstacles:
  - {shape: box, position: [0, 0, 1.5], rpy_deg: [2.5, 0, -22.5], size: [0.5, 38, 1.5]}
  - {shape: box, position: [0, 0, 1.5], rpy_deg: [-2.5, 0, -67.5], size: [0.5, 38, 1.5]}
  - {shape: box, position: [0, 0, 2.5], rpy_deg: [0, 0, 67.5], size: [0.5, 30, 5]}
