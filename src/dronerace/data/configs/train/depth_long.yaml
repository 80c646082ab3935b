# Recipe "flat depth, long segments" (docs/recipes.md), stage 3 of the shipped policy: the stage-2
# depth policy (`--config depth`) fine-tuned on random segments of 6 waypoints (4 gates to fly,
# the 5th only observed) instead of the paper's 4 (2 gates), so that it learns to leave a gate
# lined up for the next one, as a full track demands. Everything else as `depth` at the end of
# its curriculum: level-4 worlds thinned per env by u ~ U(0, hi), stress spawns, flat 16x9 depth;
# the density curriculum restarts from hi = 0 (gate bars only), as four gates in a row are new.
env_preset: depth
num_envs: 512
env:
  sim:
    compile: true
  episode:
    max_steps: 200             # 8 s: five legs of 6-18 m, one rollout (num_steps_per_env)
  world:
    generator:
      num_waypoints: 6
    bounds_lo: [-120.0, -120.0, -60.0]   # the paper's +-20 m walls would cut 6-waypoint segments
    bounds_hi: [120.0, 120.0, 100.0]     # (five legs of up to 18 m around waypoint 1 at z = 20)
encoder:
  kind: flat
policy:
  init_log_std: -1.2
  warm_start: policies/depth_stage2.pt   # scripts/train_shipped.sh passes its own stage-2 run
  warm_start_std: true         # keep the stage-2 action std
curriculum:
  enabled: true                # several gates in full clutter: no rollout finished in 49 iterations
  start: 0.0                   # (docs/recipes.md); gate bars only at first
  up: 0.5
  down: 0.3
ppo:
  num_steps_per_env: 200       # every rollout re-spawns all envs: an episode must fit in one
  minibatch_size: 25600
  num_learning_epochs: 5
run:
  iterations: 140
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
