# The paper's recipe scaled to a CPU: 36x64 depth (env preset cpu) with the scaled DCE,
# 64 envs x 160 steps (one 150-step episode fits a rollout), 4 minibatches.
env_preset: cpu
num_envs: 64
encoder:
  weights: ""          # set to `dronerace pretrain-encoder --profile cpu` output (36x64)
ppo:
  num_steps_per_env: 160
  minibatch_size: 2560
  num_learning_epochs: 5
run:
  iterations: 300
  save_interval: 10
