# Recipe "flat depth, close obstacles" (docs/recipes.md), stage 4 of an earlier release's
# policy (policies/depth_close.pt): the
# stage-3 policy (`--config depth_long`) fine-tuned on worlds whose obstacles may stand right
# beside and behind the gates, on shorter legs and smaller gates, as the hard tracks have them.
# The paper's generator keeps every obstacle out of a sphere of radius gate diagonal + extra
# clearance (1.0 m on level 4, ~3.3-3.8 m in all) around each waypoint, so a policy trained on it
# never meets a wall 1.75 m behind a gate. Here: extra clearance 0, legs of 3-18 m (level 4:
# 6-18), gates of 1.0-2.0 m (1.4-2.0). Everything else as `depth_long`.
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
  iterations: 45               # ~15 min: the whole pipeline must stay within 3 h
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
