# Obstacle-free racing without a camera (original train_rand_no_obstacle_no_cam.sh):
# 56-d state-only observations, no obstacles, no gate bars, no ground, wider waypoint ranges.
obs:
  camera: false
world:
  description: obstacle-free segments (train_rand_no_obstacle_no_cam)
  generator:
    psi_range: [-1.57, 1.57]
    theta_range: [-1.57, 1.57]
    gamma_range: [0.0, 0.5]
    r_range: [2.0, 18.0]
    init_roll_range: [-0.5, 0.5]
    init_pitch_range: [-0.5, 0.5]
    gate_flag: 0
  obstacles:
    num_trees: 0
    num_walls: 0
    ground: false
