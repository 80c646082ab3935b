# Multistory-like (hard set), in the spirit of the original multistory track (reference §14.2):
# a floor of 0.15 m slabs at z = 2.8 with two holes flown vertically (pitch -90 up, +90 down), 12
# waypoints, and poles (r 0.25 m, 2 m tall) on both storeys at least 2 m from the waypoints of their
# storey and from each other. Our own layout (poles drawn once with a fixed seed), not the original's.
name: multistory
description: "two storeys joined by floor holes, with a pole forest"
suite: [hard]
ground: 0
waypoints:
  - {position: [-9, 9, 1.4], rpy_deg: [0, 0, 0], size: 1.6, gate: false}
  - {position: [-4, 9, 1.4], rpy_deg: [0, 0, 0], size: 1.6, gate: true}
  - {position: [0.5, 6, 1.4], rpy_deg: [0, 0, -40], size: 1.6, gate: true}
  - {position: [4.5, 4.5, 1.3], rpy_deg: [0, 0, 90], size: 1.6, gate: true}
  - {position: [4.5, 8.5, 2.8], rpy_deg: [0, -90, 90], size: 1.6, gate: true}
  - {position: [4.5, 4.5, 4.4], rpy_deg: [0, 0, -90], size: 1.6, gate: true}
  - {position: [-0.5, 1.5, 4.4], rpy_deg: [0, 0, -170], size: 1.6, gate: true}
  - {position: [-6.5, 2.5, 4.4], rpy_deg: [0, 0, -90], size: 1.6, gate: true}
  - {position: [-6.5, -1.5, 2.8], rpy_deg: [0, 90, -90], size: 1.6, gate: true}
  - {position: [-4.5, -5, 1.4], rpy_deg: [0, 0, 0], size: 1.6, gate: true}
  - {position: [1, -3.5, 1.4], rpy_deg: [0, 0, 30], size: 1.6, gate: true}
  - {position: [5.5, 0, 1.6], rpy_deg: [0, 0, 60], size: 1.6, gate: true}
obstacles:
  - {shape: box, position: [-9.25, 3, 2.8], size: [2.5, 19, 0.15]}
  - {shape: box, position: [-6.5, -4.75, 2.8], size: [3, 3.5, 0.15]}
  - {shape: box, position: [-6.5, 6.25, 2.8], size: [3, 12.5, 0.15]}
  - {shape: box, position: [-1, 3, 2.8], size: [8, 19, 0.15]}
  - {shape: box, position: [4.5, 0.25, 2.8], size: [3, 13.5, 0.15]}
  - {shape: box, position: [4.5, 11.25, 2.8], size: [3, 2.5, 0.15]}
  - {shape: box, position: [7.25, 3, 2.8], size: [2.5, 19, 0.15]}
  - {shape: cylinder, position: [-9.12, 3.68, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-2.26, -5.17, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-2.43, 9.21, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-6.26, 5.42, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [0.46, 1.04, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-9.61, 9.81, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-7.76, -4.26, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [5.01, -3.07, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [2.43, 1.62, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [0.41, 3.48, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [3.36, -1.03, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-8.26, 1.44, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [2.2, 8.03, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [5.46, 11.45, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [2.12, -5.35, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [1.8, 12.37, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-5.09, 0.83, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-8.28, -5.38, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [6.06, -4.97, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-0.06, 10.28, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-6.07, 2.71, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-3.48, 4.26, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [2.62, 3.29, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-3.04, 1.08, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [1.55, -5.32, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-9.5, -6.5, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [5.25, -3.43, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [7.57, 3.54, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-0.18, -5.99, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [8.09, 9.9, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-4.24, -2.26, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-9.97, -1.19, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [7.3, 12.27, 1], radius: 0.25, length: 2}
  - {shape: cylinder, position: [-3.57, -2.31, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [1.91, 8.69, 3.875], radius: 0.25, length: 2}
  - {shape: cylinder, position: [7.96, 1.02, 1], radius: 0.25, length: 2}
