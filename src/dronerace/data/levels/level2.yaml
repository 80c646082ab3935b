# Level 2 (original script l3): twice the obstacles of level 1, every gate has bars,
# 1.0 m extra clearance, walls spread over the full segment cross-section.
description: "level 2: 8 trees, 24 walls, all gates"
generator:
  gate_flag: 1
obstacles:
  num_trees: 8
  num_walls: 24
  extra_clearance: 1.0
  wall_dist_scale: 1.0
