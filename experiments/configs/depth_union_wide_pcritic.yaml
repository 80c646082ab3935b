# Needs the code at commit d7b7d38b6219 to run (`git checkout d7b7d38b6219`): policy.critic_geometry is retired.
# (It was src/dronerace/data/configs/train/.)
# A stage-4 candidate, lost (docs/recipes.md, *A critic that sees the obstacles*): `depth_union_wide`
# with an asymmetric critic: a separate trunk of stage 3's widths (256-128-128-64) that reads the
# actor's input plus the privileged `geometry` group (the 16 obstacle primitives nearest the drone,
# exact, training only); the actor (512-256-128-64, as in the shipped stage 4) reads only what the
# drone has. At the warm start the critic is stage 3's trunk and value head, the geometry columns
# zero, so both start as stage 3.
base: depth_union_wide
env:
  obs:
    geometry: 16               # the critic's privileged input (policy.critic_geometry)
policy:
  separate_critic: true
  critic_geometry: true
  critic_hidden_dims: [256, 128, 128, 64]
