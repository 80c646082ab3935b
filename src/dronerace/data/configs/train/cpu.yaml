# The paper's recipe scaled to a CPU: 36x64 depth (env preset cpu) with the scaled DCE,
# 64 envs x 160 steps (one 150-step episode fits a rollout), 4 minibatches. Lost to PPO on the raw
# depth image (docs/recipes.md, *Every recipe we ran*, row 0: it learned to head for gates only).
env_preset: cpu
num_envs: 64
env:
  sim:
    compile: true      # first step compiles (~2 min cold); bit-identical to eager
encoder:
  weights: dce_cpu_36x64   # shipped, pretrained with `dronerace pretrain-encoder --profile cpu` (docs/learning.md)
policy:
  init_log_std: -1.0   # as the state preset: std 1 (the paper) only learned to hover there
ppo:
  num_steps_per_env: 160
  minibatch_size: 2560
  num_learning_epochs: 5
run:
  iterations: 300
  save_interval: 10
