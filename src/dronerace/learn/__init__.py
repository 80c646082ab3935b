"""Learning: depth encoder, actor-critic, PPO runner, recipes, checkpoints."""
