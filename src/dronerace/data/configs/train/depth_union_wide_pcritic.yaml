# `depth_union_wide` with an asymmetric critic (docs/recipes.md, *A critic that sees the obstacles*):
# the critic, a separate trunk of stage 3's widths (256-128-128-64), reads the actor's input plus the
# privileged `geometry` group (the 16 obstacle primitives nearest the drone, exact, training only); the
# actor (512-256-128-64, as in the shipped stage 4) reads only what the drone has. At the warm start the
# critic is stage 3's trunk and value head, the geometry columns zero, so both start as stage 3.
env_preset: depth
num_envs: 512
env:
  sim:
    compile: true
  episode:
    max_steps: 200             # 8 s, one rollout (num_steps_per_env)
  obs:
    geometry: 16               # the critic's privileged input (policy.critic_geometry)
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
  separate_critic: true
  critic_geometry: true
  critic_hidden_dims: [256, 128, 128, 64]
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
