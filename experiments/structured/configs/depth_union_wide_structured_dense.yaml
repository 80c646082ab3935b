# Stage 5 of the structured chain (issue 34): stage 4 (`depth_union_wide_structured`) continued, to win
# back the levels it lost. Stage 4 ended with its density curriculum at 0.65 (the shipped stage 4 at
# 0.80; level 4 is density 1), so this stage restarts the curriculum there, and halves every kind's
# share (0.50 -> 0.25 of the tracks) so the paper's segments get three quarters of the samples.
# Warm-started from this chain's stage 4 (train_chain.sh passes it).
base: depth_union_wide_structured
env:
  world:
    generator:
      kinds:
        share_scale: 0.5       # every share of stage 4 halved (bit for bit: tests/world/test_kinds.py)
curriculum:
  start: 0.65
run:
  iterations: 100
