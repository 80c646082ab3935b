# Stage 4 of the shipped chain (state -> depth -> depth_long -> depth_union_wide; scripts/train_shipped.sh;
# docs/recipes.md, *A wider trunk*): `depth_union` with the trunk widened from 256-128-128-64 to
# 512-256-128-64 at the warm start (learn/warm_start.py: the new units' outgoing weights start at zero,
# so the stage starts from stage 3's exact policy). Same worlds, warm start and hyperparameters; an
# iteration costs ~18 s instead of ~14 (two processes), so the stage runs the iterations that fit the
# 77.3 minutes stages 1-3 leave of the 3 h: the measured run reached iteration 270 in 77.2 min. Its last
# checkpoint is the shipped policy, src/dronerace/data/policies/shipped.pt (validation 0.542 against
# depth_union's 0.529, the same CPU).
base: depth_union
policy:
  hidden_dims: [512, 256, 128, 64]
run:
  iterations: 270
