# Stage 4 of the shipped chain (scripts/train_shipped.sh): `depth_union_wide` (obstacles beside, behind
# and between gates, tight segments, the ground near the gates; trunk widened to 512-256-128-64) with
# the structured kinds and 4x depth of `depth_structured`, warm-started from stage 3.
base: depth_union_wide
env:
  camera:
    supersample: 4
  world:
    generator:
      kinds:                   # depth_structured's mix (half the tracks), restated: a preset has one base
        zigzag: {share: 0.08}
        wide_entry: {share: 0.07}
        small_gates: {share: 0.05}
        vertical: {share: 0.05}
        low: {share: 0.05}
        line_poles: {share: 0.08}
        frames: {share: 0.04}
        cages: {share: 0.04}
        walls: {share: 0.04}
policy:
  warm_start: shipped:depth_long_structured   # stage 3, in the package (train_shipped.sh passes its own run)
