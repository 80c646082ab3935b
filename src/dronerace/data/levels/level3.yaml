# Level 3 (original script l4): level 2 plus 60 obstacles orbiting waypoints 0 and 1
# (10 each of box, capsule, wireframe, cylinder, hollow cuboid, sphere; orbit density 1).
description: "level 3: 8 trees, 24 walls, 60 orbit obstacles, all gates"
generator:
  gate_flag: 1
obstacles:
  num_trees: 8
  num_walls: 24
  num_orbit: {box: 10, capsule: 10, wireframe: 10, cylinder: 10, hollow_cuboid: 10, sphere: 10}
  orbit_density: 1.0
  extra_clearance: 1.0
  wall_dist_scale: 1.0
