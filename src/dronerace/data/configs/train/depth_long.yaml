# Stage 3 of the previous release's chain (state -> depth -> depth_long -> depth_union_wide; the shipped
# chain's `depth_long_structured` is this plus the structured kinds),
# recipe "flat depth, long segments" (experiments/narratives.md, *The long-segment failure, and stage 3*): the
# stage-2 policy (`depth`) fine-tuned on random segments of 6 waypoints (4 gates to fly, the 5th only
# observed) instead of the paper's 4 (2 gates), so that it learns to leave a gate lined up for the next
# one, as a full track demands. Everything else as `depth` at the end of its curriculum; the density
# curriculum restarts from 0 (gate bars only), as four gates in a row are new. Its last checkpoint ships
# as `shipped:depth_long` (src/dronerace/data/policies/depth_long.pt).
base: depth
env:
  episode:
    max_steps: 200             # 8 s: five legs of 6-18 m, one rollout (num_steps_per_env)
  world:
    generator:
      num_waypoints: 6
    bounds_lo: [-120.0, -120.0, -60.0]   # the paper's +-20 m walls would cut 6-waypoint segments
    bounds_hi: [120.0, 120.0, 100.0]     # (five legs of up to 18 m around waypoint 1 at z = 20)
policy:
  warm_start: shipped:depth      # stage 2, in the package (scripts/train_shipped.sh passes its own run)
  warm_start_std: true         # keep the stage-2 action std
curriculum:
  start: 0.0                   # several gates in full clutter: no rollout finished in 49 iterations
  up: 0.5                      # (experiments/narratives.md); gate bars only at first
  down: 0.3
ppo:
  num_steps_per_env: 200       # every rollout re-spawns all envs: an episode must fit in one
  minibatch_size: 25600
run:
  iterations: 140
