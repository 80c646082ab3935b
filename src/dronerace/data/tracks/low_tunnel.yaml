# Low tunnel (structured suite, issue 34): 6 low gates (openings 1.6 m wide, 1.0 m tall, centres
# 0.7-0.9 m above the ground). Gates 2-4 stand inside a tunnel 12 m long (x in [-7, 5]) with a
# ceiling whose underside is 1.8 m above the ground and side walls 3.4 m apart; gate 6 lies under
# a low bridge (underside 1.65 m). Built by hand; not drawn by the generator and never used in
# training.
name: low_tunnel
description: "6 gates 0.7-0.9 m above the ground, 3 of them in a tunnel 1.8 m high, one under a bridge"
suite: [structured]
ground: 0
waypoints:
  - {position: [-14, 0, 1.5], rpy_deg: [0, 0, 0], size: [1.6, 1.0], gate: false}
  - {position: [-9, 0, 0.9], rpy_deg: [0, 0, 0], size: [1.6, 1.0]}
  - {position: [-4, 0.6, 0.8], rpy_deg: [0, 0, 0], size: [1.6, 1.0]}
  - {position: [0, -0.6, 0.8], rpy_deg: [0, 0, 0], size: [1.6, 1.0]}
  - {position: [4, 0.4, 0.7], rpy_deg: [0, 0, 0], size: [1.6, 1.0]}
  - {position: [9, 2.5, 0.7], rpy_deg: [0, 0, 30], size: [1.6, 1.0]}
  - {position: [13, 6, 0.8], rpy_deg: [0, 0, 45], size: [1.6, 1.0]}
obstacles:
  - {shape: box, position: [-1, 0, 1.9], size: [12, 3.8, 0.2]}     # tunnel ceiling, z in [1.8, 2.0]
  - {shape: box, position: [-1, 1.8, 0.9], size: [12, 0.2, 1.8]}   # tunnel side wall, y in [1.7, 1.9]
  - {shape: box, position: [-1, -1.8, 0.9], size: [12, 0.2, 1.8]}  # tunnel side wall, y in [-1.9, -1.7]
  - {shape: box, position: [13, 6, 1.75], rpy_deg: [0, 0, 45], size: [3, 3, 0.2]}  # bridge, z in [1.65, 1.85]
