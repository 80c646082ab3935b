# Stage 5 of the shipped chain (scripts/train_shipped.sh): stage 4 continued on denser worlds with the
# kinds halved, to win back the random levels; it gives back most of the kinds, so the shipped policy
# is the weight interpolation of stages 4 and 5 (`dronerace interpolate`, alpha 0.5; docs/recipes.md).
# Stage 4 ended with its density curriculum at 0.65 (level 4 is density 1): this stage restarts the
# curriculum there, and halves every kind's share (0.50 -> 0.25 of the tracks) so the paper's segments
# get three quarters of the samples.
base: depth_union_wide_structured
env:
  world:
    generator:
      kinds:
        share_scale: 0.5       # every share of stage 4 halved (bit for bit: tests/world/test_kinds.py)
policy:
  warm_start: shipped:depth_union_wide_structured   # stage 4, in the package (train_shipped.sh passes its own)
curriculum:
  start: 0.65
run:
  iterations: 100
