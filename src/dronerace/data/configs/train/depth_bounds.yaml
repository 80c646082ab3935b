# Recipe "flat depth, near ground, close walls" (docs/recipes.md, *Gates near the ground*): the sixth
# stage `depth_ground` (from the `depth_mix` policy) with the virtual walls closed in as well: per env
# and horizontal axis, U(3, 8) m beyond the track's outermost waypoints (world.bounds_margin), where
# the named tracks' ±20 m walls stand 4 m past their outer gates and every earlier stage had them at
# ±120 m. Sized for two processes (RANKS=2 in scripts/stages.sh); not part of train_shipped.sh.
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
    bounds_margin: [3.0, 8.0]
encoder:
  kind: flat
policy:
  init_log_std: -1.2
  warm_start: policies/two_process/stage5.pt   # the depth_mix run's last checkpoint
  warm_start_std: true
curriculum:
  enabled: true
  start: 0.5                   # the depth_mix run ended at density 0.65
  up: 0.5
  down: 0.3
ppo:
  learning_rate: 1.0e-4        # a tenth of the default: from 1e-3 a fresh Adam's first update moved
                               # the policy by KL 4.9 and took its rollout success from 0.47 to 0.08
  num_steps_per_env: 200
  minibatch_size: 25600
  num_learning_epochs: 5
run:
  iterations: 60
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
