# Stage 4 of the previous release (experiments/two_process/stage4u.pt; experiments/README.md, row
# `depth_union`; experiments/narratives.md, *Stages 4-6 as one stage*), not in today's chain: the shipped
# stage 4 (`depth_union_wide`: the worlds of `depth_ground` trained as one stage 4 from stage 3, the
# density curriculum from 0, instead of three stages that each displaced the one before) with the
# paper's trunk, 256-128-128-64, for 320 iterations: 73.5 min on two processes (RANKS=2 in
# scripts/stages.sh; the measured run: 260, then --resume with run.iterations=320), so that stages 1-4
# took 176.2 min. Run from the repository: dronerace train --config experiments/configs/depth_union.yaml
base: depth_union_wide
policy:
  hidden_dims: [256, 128, 128, 64]
run:
  iterations: 320
