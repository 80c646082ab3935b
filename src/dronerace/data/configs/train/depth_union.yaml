# Stage 4 of the shipped recipe (docs/recipes.md, *The recipe that ships*; scripts/train_shipped.sh),
# "flat depth, stages 4-6 in one" (*Stages 4-6 as one stage*): the worlds of
# the last stage `depth_ground` (stage 4's close obstacles and blockers, a tight segment on half the
# tracks, the ground within reach of the lowest gate) trained as one stage 4 from stage 3
# (`depth_long`'s end), with the density curriculum from 0, instead of three stages that each
# displaced the one before. 320 iterations: 73.5 min on two processes (RANKS=2 in scripts/stages.sh;
# the measured run: 260, then --resume with run.iterations=320), so that stages 1-4 take 176.2 min;
# its last checkpoint is policies/shipped.pt.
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
      ground_dist: [-1.5, 2.0]
    bounds_lo: [-120.0, -120.0, -60.0]
    bounds_hi: [120.0, 120.0, 100.0]
encoder:
  kind: flat
policy:
  init_log_std: -1.2
  warm_start: policies/two_process/stage3.pt   # the two-process depth_long run's last checkpoint
  warm_start_std: true
curriculum:
  enabled: true
  start: 0.0                   # close obstacles, blockers, tight segments and ground are new
  up: 0.5
  down: 0.3
ppo:
  num_steps_per_env: 200
  minibatch_size: 25600
  num_learning_epochs: 5
run:
  iterations: 320
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
