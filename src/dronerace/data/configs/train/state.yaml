# Stage 1 of the shipped chain (state -> depth_structured -> ... ; scripts/train_shipped.sh
# runs it with --seed 0; its last checkpoint ships as `shipped:state`, src/dronerace/data/policies/state.pt):
# obstacle-free, camera-less racing (env preset state, 56-d observations), sized for 2 CPU cores.
env_preset: state
num_envs: 256
env:
  sim:
    compile: true      # 3x env-steps/s at N=256 (bit-identical to eager); first step compiles (~2 min cold)
policy:
  init_log_std: -1.0   # std 0.37 at start (paper: 0, std 1); measured: passes gates where std 1 only hovers
ppo:
  num_steps_per_env: 160
  minibatch_size: 10240
  num_learning_epochs: 5
run:
  iterations: 400      # 26 min on one CPU thread (measured, seed 0)
  save_interval: 10
