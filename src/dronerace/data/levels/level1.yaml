# Level 1 = the training distribution of the paper policy (paper §IV-B; original script
# test_cam_rand_l1.sh, §2.4/§14.3): 4 trees + 12 walls, random gates, psi/theta ±0.3,
# gamma 0-0.2, initial roll/pitch ±0.2. These are the WorldCfg defaults, so nothing to change.
# Presets list only what differs from the defaults; tests/world/test_levels.py pins the table.
description: "level 1: 4 trees, 12 walls, random gates (training distribution)"
