# The paper's training run (reference §13): 512 envs x 1024 steps = 524,288 samples per iteration,
# 16 minibatches of 32768, 8 epochs, 1000 iterations, new random tracks before every rollout.
# The PPO defaults of TrainCfg are the paper's values; only the run size is stated here.
env_preset: paper
num_envs: 512
encoder:
  weights: ""          # set to a pretrain-encoder output (270x480) or the Aerial Gym DCE file
ppo:
  num_steps_per_env: 1024
  minibatch_size: 32768
run:
  iterations: 1000
  save_interval: 50
