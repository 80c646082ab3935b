# Recipe "flat depth, slalom" (docs/recipes.md), stage 5: the stage-4 policy (`--config depth_block`)
# fine-tuned on random slaloms: legs of 3-6 m, the next gate up to 0.6 rad (34 deg) oblique to the
# path, and a blocker across the straight line of every flown segment (times the curriculum's
# density scale), in the `depth_block` worlds otherwise. The hard `walls` track is such a slalom
# (4 m legs, gates 30 deg oblique, a wall on every line); stage 4's legs of 3-18 m rarely are.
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
      r_range: [3.0, 6.0]
      size_range: [1.0, 2.0]
      gamma_range: [0.0, 0.6]
    obstacles:
      extra_clearance: 0.0
      blocker_share: 1.0
    bounds_lo: [-120.0, -120.0, -60.0]
    bounds_hi: [120.0, 120.0, 100.0]
encoder:
  kind: flat
policy:
  init_log_std: -1.2
  warm_start: policies/depth_block.pt   # the one-process depth_block stage 4 (the previous release)
  warm_start_std: true
curriculum:
  enabled: true
  start: 0.0                   # short oblique legs are new: gate bars only at first
  up: 0.5
  down: 0.3
ppo:
  num_steps_per_env: 200
  minibatch_size: 25600
  num_learning_epochs: 5
run:
  iterations: 60
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
