# Recipe "flat depth, blockers" (docs/recipes.md), stage 4 of the previous release's policy
# (policies/depth_block.pt): the stage-3 policy
# (`--config depth_long`) fine-tuned on the `depth_close` worlds (obstacles right beside and behind
# the gates, legs of 3-18 m, gates of 1.0-2.0 m) where, in addition, each flown segment holds with
# probability 1/2 (times the curriculum's density scale) a blocker: a wall across the straight line
# between its two gates, between their bars (world.obstacles.blocker_share). The paper's generator
# never puts an obstacle on that line near a gate; hand-made slaloms (the hard `walls` track) do.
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
    bounds_lo: [-120.0, -120.0, -60.0]
    bounds_hi: [120.0, 120.0, 100.0]
encoder:
  kind: flat
policy:
  init_log_std: -1.2
  warm_start: policies/depth_stage3.pt   # scripts/train_shipped.sh passes its own stage-3 run
  warm_start_std: true
curriculum:
  enabled: true
  start: 0.0                   # close obstacles are new: gate bars only at first
  up: 0.5
  down: 0.3
ppo:
  num_steps_per_env: 200
  minibatch_size: 25600
  num_learning_epochs: 5
run:
  iterations: 62               # ~15.5 min: the whole pipeline must stay within 3 h (the shipped run:
                               # 45 iterations, then --resume with run.iterations=62)
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
