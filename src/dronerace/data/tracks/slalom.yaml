# Slalom round trunks (structured suite, issue 34): 6 gates of 1.7 m alternating 1.5 m either side
# of the x-axis, 5 m apart along it; a trunk stands on the straight line between each pair of
# consecutive gates, at its midpoint, so the drone must curve round every trunk. Built by hand;
# not drawn by the generator and never used in training.
name: slalom
description: "6 gates alternating sides; a trunk stands on the straight line midway between each pair"
suite: [structured]
ground: 0
waypoints:
  - {position: [-15, 0, 1.5], rpy_deg: [0, 0, 0], size: 1.7, gate: false}
  - {position: [-11, 1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [-6, -1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [-1, 1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [4, -1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [9, 1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
  - {position: [14, -1.5, 1.5], rpy_deg: [0, 0, 0], size: 1.7}
obstacles:  # vertical trunks 4 m tall, standing on the ground
  - {shape: cylinder, position: [-8.5, 0, 2], radius: 0.15, length: 4}
  - {shape: cylinder, position: [-3.5, 0, 2], radius: 0.2, length: 4}
  - {shape: cylinder, position: [1.5, 0, 2], radius: 0.25, length: 4}
  - {shape: cylinder, position: [6.5, 0, 2], radius: 0.2, length: 4}
  - {shape: cylinder, position: [11.5, 0, 2], radius: 0.15, length: 4}
