# Level 4 (original script l5): the obstacles of level 3 with sharper segments:
# psi ±1.0, theta ±0.4, gamma 0-0.3, initial roll/pitch ±0.3.
description: "level 4: level 3 with sharper turns"
generator:
  gate_flag: 1
  psi_range: [-1.0, 1.0]
  theta_range: [-0.4, 0.4]
  gamma_range: [0.0, 0.3]
  init_roll_range: [-0.3, 0.3]
  init_pitch_range: [-0.3, 0.3]
obstacles:
  num_trees: 8
  num_walls: 24
  num_orbit: {box: 10, capsule: 10, wireframe: 10, cylinder: 10, hollow_cuboid: 10, sphere: 10}
  orbit_density: 1.0
  extra_clearance: 1.0
  wall_dist_scale: 1.0
