# Stage 4 of the shipped recipe (docs/recipes.md, *A wider trunk*; scripts/train_shipped.sh):
# `depth_union` with the trunk widened from 256-128-128-64 to 512-256-128-64 at the warm start
# (learn/warm_start.py: the new units' outgoing weights start at zero, so the stage starts from
# stage 3's exact policy). Same worlds, warm start and hyperparameters as depth_union; an iteration
# costs ~18 s instead of ~14 (two processes), so the stage runs the iterations that fit the 77.3
# minutes stages 1-3 leave of the 3 h: the measured run reached iteration 270 in 77.2 min. Its last
# checkpoint is policies/shipped.pt (validation 0.542 against depth_union's 0.529, the same CPU).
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
  hidden_dims: [512, 256, 128, 64]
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
  iterations: 270
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
