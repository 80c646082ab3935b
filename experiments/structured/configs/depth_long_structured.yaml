# Stage 3 of the structured chain (issue 34): the shipped chain's stage 3 (`depth_long`) with the kinds
# and 4x depth of `depth_structured`, warm-started from experiments/structured/stage2_structured.pt.
base: depth_long
env:
  camera:
    supersample: 4
  world:
    generator:
      kinds:
        zigzag: {share: 0.08}
        wide_entry: {share: 0.07}
        small_gates: {share: 0.05}
        vertical: {share: 0.05}
        low: {share: 0.05}
        line_poles: {share: 0.08}
        frames: {share: 0.04}
        cages: {share: 0.04}
        walls: {share: 0.04}
