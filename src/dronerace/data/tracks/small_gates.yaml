# Small gates (structured suite, issue 34): a run of 9 gates of 1.0 m (the random levels draw
# 1.4-2.0 m) on short legs of 3.8-4.0 m that turn 27-67 deg at every gate, each gate facing the
# bisector of its incoming and outgoing legs (the last one along its incoming leg), heights
# 1.3-2.2 m. No obstacles but the gate frames. Built by hand; not drawn by the generator and
# never used in training.
name: small_gates
description: "9 gates of 1.0 m on short legs of about 4 m, turning 27-67 deg at each"
suite: [structured]
ground: 0
waypoints:
  - {position: [-14, -3, 1.5], rpy_deg: [0, 0, 0], size: 1.0, gate: false}
  - {position: [-10.5, -1.5, 1.6], rpy_deg: [0, 0, 0], size: 1.0}
  - {position: [-7, -3, 2.0], rpy_deg: [0, 0, 2], size: 1.0}
  - {position: [-3.5, -1.2, 1.4], rpy_deg: [0, 0, 0], size: 1.0}
  - {position: [0, -3, 1.8], rpy_deg: [0, 0, 6], size: 1.0}
  - {position: [3, -0.5, 2.2], rpy_deg: [0, 0, 53], size: 1.0}
  - {position: [4.5, 3, 1.6], rpy_deg: [0, 0, 98], size: 1.0}
  - {position: [2, 6, 1.3], rpy_deg: [0, 0, 143], size: 1.0}
  - {position: [-1.5, 7.5, 1.8], rpy_deg: [0, 0, 180], size: 1.0}
  - {position: [-5, 6, 1.5], rpy_deg: [0, 0, -157], size: 1.0}
