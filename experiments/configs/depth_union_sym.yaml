# Needs the code at commit d7b7d38b6219 to run (`git checkout d7b7d38b6219`): ppo.mirror_augment is retired.
# (It was src/dronerace/data/configs/train/.)
# A stage-4 candidate, lost (docs/recipes.md, *Left and right*): `depth_union` with left-right mirror
# augmentation (ppo.mirror_augment): every PPO minibatch also holds each sample's mirror image (the
# previous release's policy is not mirror-symmetric: rmua without obstacles 64 %, the mirrored track
# 100 %). Same worlds, warm start and hyperparameters; the update does twice the work, so the stage
# runs the iterations that fit the 77.3 minutes stages 1-3 leave of the 3 h: the measured run (two
# processes) reached iteration 310 in 76.8 min. Lost on validation (0.501 against 0.530).
base: depth_union
ppo:
  mirror_augment: true
run:
  iterations: 310
