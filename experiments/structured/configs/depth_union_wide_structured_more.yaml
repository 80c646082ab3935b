# Stage 4b of the structured chain (issue 34): stage 4 (`depth_union_wide_structured`) continued at the
# same mix, to win back the levels it lost without giving up the kinds (stage 5 halved their shares and
# lost the structured suite). Stage 4 ended with its density curriculum at 0.65, still rising by one
# step in 30 iterations (the paper's segments finish 0.41-0.49 of their rollouts there, at the 0.5
# step-up threshold), the shipped stage 4 at 0.80; level 4 is density 1. So this stage restarts the
# curriculum at 0.80, where the shipped stage 4 ended (it falls only below a rollout success of 0.3),
# for 120 more iterations. Warm-started from this chain's stage 4 (train_chain.sh passes it).
base: depth_union_wide_structured
curriculum:
  start: 0.8
run:
  iterations: 120
