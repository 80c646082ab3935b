# Needs the code at commit d7b7d38b6219 to run (`git checkout d7b7d38b6219`): dagger.* is retired.
# (It was src/dronerace/data/configs/train/.)
# Recipe "teacher -> student", lost (docs/recipes.md, *Teacher and student*): the deployable flat-depth
# policy of stage 2 (`depth`: 16x9 depth image + state + waypoints + last action, warm-started from the
# state policy, level-4 worlds under the density curriculum), trained by DAgger on the labels of a
# privileged teacher (`--config teacher`) instead of by PPO. The env computes the teacher's `geometry`
# group too; the student never reads it (its checkpoint does not list it).
#   dronerace train --config student dagger.teacher=runs/teacher/checkpoints/model_000300.pt
base: depth
env:
  obs:
    geometry: 16               # the teacher's input (must match the teacher's env.obs.geometry)
dagger:
  teacher: runs/teacher        # a teacher run (its newest checkpoint) or checkpoint file
  teacher_share: 0.5
  share_decay: 0.8
  share_min: 0.0625
  learning_rate: 5.0e-4
curriculum:
  enabled: true                # follows the student's own success (the envs it flies)
run:
  iterations: 150
