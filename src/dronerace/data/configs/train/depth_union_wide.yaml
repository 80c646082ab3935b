# Stage 4 of the previous release's chain (state -> depth -> depth_long -> depth_union_wide; the shipped
# chain's `depth_union_wide_structured` is this plus the structured kinds; docs/recipes.md, *The previous release*): stage 3 (`depth_long`'s end, `shipped:depth_long`) on the
# widest worlds, all at once: obstacles right beside and behind the gates (no extra clearance), legs
# of 3-18 m and gates of 1.0-2.0 m, a blocker across the straight line between two gates on each
# flown segment with probability 0.5 (times the curriculum's density scale), a tight segment on half
# the tracks (world.generator.mix), the ground within reach of the lowest gate; the density curriculum
# restarts from 0. The trunk is widened from 256-128-128-64 to 512-256-128-64 at the warm start
# (learn/warm_start.py: the new units' outgoing weights start at zero, so the stage starts from stage
# 3's exact policy). An iteration costs ~18 s (two processes), so the stage runs the iterations that
# fit the 77.3 minutes stages 1-3 leave of the 3 h: the measured run reached iteration 270 in 77.2 min.
# Its last checkpoint was the shipped policy until 2026-12-25, now experiments/two_process/stage4w.pt (validation 0.542;
# the same stage with the paper's trunk, the previous release `depth_union` in experiments/configs/,
# 0.529 on the same CPU).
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
  hidden_dims: [512, 256, 128, 64]
  warm_start: shipped:depth_long   # stage 3, in the package (scripts/train_shipped.sh passes its own run)
run:
  iterations: 270
