# A stage 4 candidate (docs/recipes.md, *Left and right*): `depth_union` with left-right mirror
# augmentation (ppo.mirror_augment): every PPO minibatch also holds each sample's mirror image. The
# shipped policy is not mirror-symmetric (rmua without obstacles: 64 %, the mirrored track 100 %).
# Same worlds, warm start and hyperparameters as depth_union; the update does twice the work, so the
# stage runs the iterations that fit the 77.3 minutes stages 1-3 leave of the 3 h: the measured run
# (two processes) reached iteration 310 in 76.8 min. Lost on validation (0.501 against 0.530).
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
  mirror_augment: true
run:
  iterations: 310
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
