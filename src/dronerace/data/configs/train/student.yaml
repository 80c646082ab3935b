# Recipe "teacher -> student" (docs/recipes.md, *Teacher and student*): the deployable flat-depth
# policy of `--config depth` (16x9 depth image + state + waypoints + last action, warm-started from
# the shipped state policy, level-4 worlds under the density curriculum), trained by DAgger on the
# labels of a privileged teacher (`--config teacher`) instead of by PPO. The env computes the
# teacher's `geometry` group too; the student never reads it (its checkpoint does not list it).
#   dronerace train --config student dagger.teacher=runs/teacher/checkpoints/model_000300.pt
env_preset: depth
num_envs: 512
env:
  sim:
    compile: true
  obs:
    geometry: 16               # the teacher's input (must match the teacher's env.obs.geometry)
encoder:
  kind: flat
policy:
  init_log_std: -1.2
  warm_start: policies/state_obstacle_free.pt
  warm_start_std: false
dagger:
  teacher: runs/teacher        # a teacher run (its newest checkpoint) or checkpoint file
  teacher_share: 0.5
  share_decay: 0.8
  share_min: 0.0625
  learning_rate: 5.0e-4
ppo:
  num_steps_per_env: 128
  minibatch_size: 16384
  num_learning_epochs: 5
curriculum:
  enabled: true                # follows the student's own success (the envs it flies)
  start: 0.2
  up: 0.7
  down: 0.5
run:
  iterations: 150
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
