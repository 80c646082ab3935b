# Sharp entries (structured suite, issue 34): 7 gates of 1.7 m on legs of 5-5.5 m; each gate faces
# along the leg that leaves it, so the course turns 60-120 deg (60, 105, 120, 90, 75, 100, 80) at
# the gates and each gate faces that far away from the straight line that reaches it (the paper's
# random segments keep it within 0.3 rad, 17 deg). The drone swings wide and turns
# before every gate; past 90 deg it comes at the gate from its front side, flies round its frame
# and turns back in. No obstacles but the gate frames. Built by hand; not drawn by the generator
# and never used in training.
name: sharp_entry
description: "7 gates each facing 60-120 deg away from the straight line that reaches it"
suite: [structured]
ground: 0
waypoints:
  - {position: [-13, -7, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: false}
  - {position: [-8, -7, 1.5], rpy_deg: [0, 0, 60], size: 1.7}
  - {position: [-5.25, -2.24, 1.8], rpy_deg: [0, 0, -45], size: 1.7}
  - {position: [-1.36, -6.13, 1.5], rpy_deg: [0, 0, 75], size: 1.7}
  - {position: [0.06, -0.82, 2.0], rpy_deg: [0, 0, 165], size: 1.7}
  - {position: [-4.77, 0.47, 1.6], rpy_deg: [0, 0, 90], size: 1.7}
  - {position: [-4.77, 5.97, 2.0], rpy_deg: [0, 0, -170], size: 1.7}
  - {position: [-10.19, 5.01, 1.5], rpy_deg: [0, 0, -90], size: 1.7}
