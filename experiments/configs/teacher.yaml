# Needs the code at commit d7b7d38b6219 to run (`git checkout d7b7d38b6219`): env.obs.geometry is retired.
# (It was src/dronerace/data/configs/train/.)
# Recipe "privileged teacher", lost (docs/recipes.md, *Teacher and student*): stage 2 of the shipped
# chain (`depth`: level-4 worlds thinned by the density curriculum, stress spawns, warm start from the
# state policy) with the camera off and the privileged `geometry` group on: the exact pose, shape and
# distance of the 16 nearest obstacle primitives (a tree is about 7, a wall 1; gate bars are left out,
# the waypoint corners place them) and the height above the ground. No rendering. Training only: a
# teacher cannot be deployed; `--config student dagger.teacher=RUN` distils it into a depth policy.
base: depth
env:
  obs:
    camera: false
    geometry: 16
encoder:
  kind: dce                    # TrainCfg's default; unused without a camera (`depth` sets flat)
run:
  iterations: 300
