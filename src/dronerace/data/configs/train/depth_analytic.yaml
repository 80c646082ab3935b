# Stage 2 of the previous release's chain (`depth`) learned with analytic policy gradients instead of PPO
# (learn/analytic.py; docs/analytic.md): the same worlds, curriculum, warm start from the state
# policy and 128 steps per env per iteration, here one window of 128 steps (one Adam step), the
# gradient undecayed through the whole rollout. Lost to PPO on the same clock (docs/analytic.md).
base: depth
analytic:
  enabled: true
  backward: surrogate          # benchmarks/gradients.py: closed loop as good as the real step's, for less
  horizon: 128                 # windows of 32 with decay 0.9 lost the warm start's success within 25 iterations
  gradient_decay: 1.0
  learning_rate: 1.2e-4
