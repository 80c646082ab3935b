# Stage 2 of the previous release's chain (state -> depth -> depth_long -> depth_union_wide; the shipped
# chain's stage 2, `depth_structured`, is this plus the structured kinds), recipe "flat depth"
# (docs/recipes.md, *The previous release*): PPO on the raw 16x9 depth image
# (per-pixel nearness, no encoder) + state + waypoints + last action, warm-started from the stage-1
# state policy (its weights copied, the depth columns at zero, the action std restarted at 0.30), on
# level-4 worlds thinned by an obstacle-density curriculum (env preset depth). Its last checkpoint ships
# as `shipped:depth` (src/dronerace/data/policies/depth.pt).
env_preset: depth
num_envs: 512
env:
  sim:
    compile: true
encoder:
  kind: flat
policy:
  init_log_std: -1.2           # std 0.30 after the warm start (the state policy ended at 0.12)
  warm_start: shipped:state      # stage 1, in the package (scripts/train_shipped.sh passes its own run)
  warm_start_std: false
ppo:
  num_steps_per_env: 128
  minibatch_size: 16384
  num_learning_epochs: 5
curriculum:
  enabled: true                # density bound 0.2 -> up to 1 (level 4) as the rollout success allows
  start: 0.2
  up: 0.7
  down: 0.5
run:
  iterations: 356            # stage 2 of both chains ended here (then stage 3, `depth_long`)
  save_interval: 5
  keep_checkpoints: 1000       # every checkpoint stays: benchmarks/train.py --curve reads them all
