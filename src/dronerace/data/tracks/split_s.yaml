# Split-S (structured suite, issue 34): twice a high gate (centre 6 m above the ground) followed
# by a gate 4 m below it and 2 m behind it facing the opposite way, so the drone rolls over and
# pulls a half loop down between them: gates 2 -> 3 (first along +x, then back along -x) and
# gates 5 -> 6 (along -x, then back along +x); gates 1, 4 and 7 lead in and out. 1.7 m gates,
# no obstacles but the gate frames. Built by hand; not drawn by the generator and never used in
# training.
name: split_s
description: "two split-S: a gate 6 m up, then one 4 m below and 2 m behind it facing back"
suite: [structured]
ground: 0
waypoints:
  - {position: [-13, -2, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: false}
  - {position: [-7, -2, 2.5], rpy_deg: [0, -20, 15], size: 1.7}
  - {position: [0, 0, 6], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [-2, 0, 2], rpy_deg: [0, 0, 180], size: 1.7}
  - {position: [-9, 2.5, 2], rpy_deg: [0, 0, 180], size: 1.7}
  - {position: [-15, 5, 6], rpy_deg: [0, 0, 180], size: 1.7}
  - {position: [-13, 5, 2], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [-6, 6, 2], rpy_deg: [0, 0, 0], size: 1.7}
