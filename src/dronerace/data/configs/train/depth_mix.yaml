# Recipe "flat depth, tight segments" (docs/recipes.md, *Two processes on two cores*): a fifth
# stage, the stage-4 policy fine-tuned on the `depth_block` worlds where half the envs (per track)
# draw a tight segment instead (world.generator.mix: legs of 3-8 m, turns up to ±90°, climbs up to
# ±0.8 rad, normals up to 0.8 rad oblique), the geometry of the hard tracks' gate sequences; the
# other half keeps stage 4's, so that the long segments are not displaced (a fine-tuning on the tight
# ranges alone forgot them: docs/recipes.md, *Where the hard tracks fail*). Sized for two processes
# (RANKS=2 in scripts/stages.sh: 8-13 s per iteration on two cores in the measured run; not part of train_shipped.sh).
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
      mix:
        share: 0.5
    obstacles:
      extra_clearance: 0.0
      blocker_share: 0.5
    bounds_lo: [-120.0, -120.0, -60.0]
    bounds_hi: [120.0, 120.0, 100.0]
encoder:
  kind: flat
policy:
  init_log_std: -1.2
  warm_start: policies/two_process/stage4.pt   # the two-process depth_block run's last checkpoint
  warm_start_std: true
curriculum:
  enabled: true
  start: 0.0                   # the tight segments are new: gate bars only at first
  up: 0.5
  down: 0.3
ppo:
  num_steps_per_env: 200
  minibatch_size: 25600
  num_learning_epochs: 5
run:
  iterations: 150
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
