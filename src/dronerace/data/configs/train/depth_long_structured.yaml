# Stage 3 of the shipped chain (scripts/train_shipped.sh): `depth_long` (6-waypoint segments, to keep
# racing after two gates) with the structured kinds and 4x depth of `depth_structured`, warm-started
# from stage 2 (docs/recipes.md, *The recipe that ships*).
base: depth_long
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
  warm_start: shipped:depth_structured   # stage 2, in the package (scripts/train_shipped.sh passes its own run)
