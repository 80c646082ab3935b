# Stage 4 of the previous release (experiments/two_process/stage4u.pt; docs/recipes.md, *Stages 4-6 as one
# stage*), not in today's chain, whose stage 4 `depth_union_wide` is this preset with a wider trunk:
# "flat depth, stages 4-6 in one": the worlds of `depth_ground` (close obstacles and blockers, a tight
# segment on half the tracks, the ground within reach of the lowest gate) trained as one stage 4 from
# stage 3 (`depth_long`'s end), with the density curriculum from 0, instead of three stages that each
# displaced the one before. 320 iterations: 73.5 min on two processes (RANKS=2 in scripts/stages.sh;
# the measured run: 260, then --resume with run.iterations=320), so that stages 1-4 took 176.2 min.
base: depth_long
env:
  world:
    generator:
      r_range: [3.0, 18.0]
      size_range: [1.0, 2.0]
      mix:
        share: 0.5
    obstacles:
      extra_clearance: 0.0
      blocker_share: 0.5
      ground_dist: [-1.5, 2.0]
policy:
  warm_start: policies/two_process/stage3.pt   # the two-process depth_long run's last checkpoint
run:
  iterations: 320
