# Recipe "flat depth, cages and poles" (docs/recipes.md, *Cages and poles*), a stage-4 replacement that
# lost: `depth_block` from the stage-3 policy where, in addition, each gate sits inside a wireframe cage
# with probability 1/2 and has a pole 1.5-4 m behind it with probability 1/2, both times the
# curriculum's density scale (world.obstacles.dressing). Hand-made tracks put such obstacles right at
# a gate (wavy_eight_obstacles: 6 m cages with 1 m bars, 0.3 m poles), which the paper's generator
# never does. 55 iterations fit the 17.4 minutes that stages 1-3 leave of the 3 h.
env_preset: depth
num_envs: 512
env:
  sim:
    compile: true
  episode:
    max_steps: 200             # 8 s, one rollout (num_steps_per_env)
  world:
    generator:
      num_waypoints: 6
      r_range: [3.0, 18.0]
      size_range: [1.0, 2.0]
    obstacles:
      extra_clearance: 0.0
      blocker_share: 0.5
      dressing:
        cage_share: 0.5
        pole_share: 0.5
    bounds_lo: [-120.0, -120.0, -60.0]
    bounds_hi: [120.0, 120.0, 100.0]
encoder:
  kind: flat
policy:
  init_log_std: -1.2
  warm_start: policies/depth_stage3.pt
  warm_start_std: true
curriculum:
  enabled: true
  start: 0.0
  up: 0.5
  down: 0.3
ppo:
  num_steps_per_env: 200
  minibatch_size: 25600
  num_learning_epochs: 5
run:
  iterations: 55
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
