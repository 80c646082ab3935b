# A lost experiment's preset, not installed (it was src/dronerace/data/configs/train/): run it from the
# repository, `dronerace train --config experiments/configs/depth_bounds.yaml`.
# A variant of the sixth stage, lost (experiments/narratives.md, *Gates near the ground*, "Walls as close as the
# named tracks'"): `depth_ground` (from the `depth_mix` policy) with the virtual walls closed in as
# well: per env and horizontal axis, U(3, 8) m beyond the track's outermost waypoints
# (world.bounds_margin), where the named tracks' ±20 m walls stand 4 m past their outer gates and
# every earlier stage had them at ±120 m. Sized for two processes (RANKS=2 in scripts/stages.sh).
base: depth_ground
env:
  world:
    bounds_margin: [3.0, 8.0]
ppo:
  learning_rate: 1.0e-4        # a tenth of the default: from 1e-3 a fresh Adam's first update moved
                               # the policy by KL 4.9 and took its rollout success from 0.47 to 0.08
