# depth_analytic with the critic (SHAC; learn/analytic_critic.py, docs/analytic.md *How it learns*): every
# window closed by the critic's value of its last state, a crash cost of 10 loss units on crash steps
# (the defaults: gamma 0.99, lambda 0.95, critic 128-64, Adam 1e-3, 4 epochs of 4 minibatches per window).
# Windows of 32 steps (four Adam steps per iteration), since the critic is there to stand for what a
# short window cuts off. Measured against PPO (run analytic-critic-w32, docs/analytic.md): it lost,
# validation 0 from the seventh minute, the policy slowed until no rollout finished.
base: depth_analytic
analytic:
  critic: true
  horizon: 32
