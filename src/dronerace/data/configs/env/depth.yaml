# The flat-depth recipe's training env (docs/recipes.md): a 16x9 depth image min-pooled from a
# 32x18 render (no encoder reads it, the policy does; thin branches fall between the rays of a
# direct 16x9 render), level-4 worlds (sharp turns, trees, walls, orbit shapes, bars on every
# gate) whose obstacle counts each env thins by u ~ U(0, 1) (the train preset's curriculum moves
# the upper bound), spawns as wide as the evaluation's stress initialization.
camera:
  width: 16
  height: 9
  supersample: 2       # render 32x18, min-pool 2x2 blocks
  cpu_threads: 1       # one core per training process (a second run can use the other)
init:
  roll_max: 1.57
  lin_vel_max: 2.0
  ang_vel_max: 2.0
  aer_max: 0.5
  throttle: [-1.0, 0.0]
world:
  description: "flat-depth training: level 4 with per-env obstacle density U(0, 1)"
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
    density_scale: [0.0, 1.0]
