# Spiral climb (structured suite, issue 34): 9 gates of 1.7 m on a helix of radius 5 m round a
# column (radius 1 m, 12 m tall), counter-clockwise seen from above. Waypoint k (k = 0..9) lies at
# the angle theta_k = -90 + 60 k deg about the z-axis, (5 cos theta_k, 5 sin theta_k, 1.5 + 0.8 k),
# facing along the helix: yaw theta_k + 90 deg, pitch -8.7 deg (the climb, atan(0.8 / (5 pi / 3))),
# rounded to -9. 1.5 turns, 7.2 m of climb. Built by hand; not drawn by the generator and never
# used in training.
name: spiral_climb
description: "9 gates on a climbing helix of radius 5 m round a column, 1.5 turns, 7.2 m up"
suite: [structured]
ground: 0
waypoints:
  - {position: [0, -5, 1.5], rpy_deg: [0, -9, 0], size: 1.7, gate: false}
  - {position: [4.330, -2.5, 2.3], rpy_deg: [0, -9, 60], size: 1.7}
  - {position: [4.330, 2.5, 3.1], rpy_deg: [0, -9, 120], size: 1.7}
  - {position: [0, 5, 3.9], rpy_deg: [0, -9, 180], size: 1.7}
  - {position: [-4.330, 2.5, 4.7], rpy_deg: [0, -9, -120], size: 1.7}
  - {position: [-4.330, -2.5, 5.5], rpy_deg: [0, -9, -60], size: 1.7}
  - {position: [0, -5, 6.3], rpy_deg: [0, -9, 0], size: 1.7}
  - {position: [4.330, -2.5, 7.1], rpy_deg: [0, -9, 60], size: 1.7}
  - {position: [4.330, 2.5, 7.9], rpy_deg: [0, -9, 120], size: 1.7}
  - {position: [0, 5, 8.7], rpy_deg: [0, -9, 180], size: 1.7}
obstacles:
  - {shape: cylinder, position: [0, 0, 6], radius: 1, length: 12}  # the column, z in [0, 12]
