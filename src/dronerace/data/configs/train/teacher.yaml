# Recipe "privileged teacher" (docs/recipes.md, *Teacher and student*): stage 2 of the shipped
# recipe (`--config depth`: level-4 worlds thinned by the density curriculum, stress spawns,
# warm start from the shipped state policy) with the camera off and the privileged `geometry`
# group on: the exact pose, shape and distance of the 16 nearest obstacle primitives (a tree is
# about 7, a wall 1; gate bars are left out, the waypoint corners place them) and the height above
# the ground. No rendering. Training only: a teacher cannot be
# deployed; `--config student dagger.teacher=RUN` distils it into a depth policy.
env_preset: depth
num_envs: 512
env:
  sim:
    compile: true
  obs:
    camera: false
    geometry: 16
policy:
  init_log_std: -1.2
  warm_start: policies/state_obstacle_free.pt
  warm_start_std: false
ppo:
  num_steps_per_env: 128
  minibatch_size: 16384
  num_learning_epochs: 5
curriculum:
  enabled: true
  start: 0.2
  up: 0.7
  down: 0.5
run:
  iterations: 300
  save_interval: 5
  keep_checkpoints: 1000
  torch_threads: 1
