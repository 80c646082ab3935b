# Stage 2 of the shipped chain (scripts/train_shipped.sh; docs/recipes.md, docs/tracks.md): `depth` with half the envs drawing a
# structured segment kind instead of the paper's segments, from the first depth stage on
# (world.generator.kinds, docs/world.md *Structured segment kinds*): zigzags of short legs, entries up
# to 120° off the gate normal, 1.0 m gates, a gate facing up or down (half of them holes through a
# floor), ground and walls close to the gates, poles across the straight line, gates set in walls, in
# cages, and walls across the line. The obstacles of the kinds follow the density curriculum; their
# geometry does not. The depth input is rendered at 4x (64x36 rays) and min-pooled to 16x9, so that a
# 0.1 m pole shows at 4 m in >= 95 % of frames (docs/camera.md, BENCHMARKS thin_poles; `depth` renders
# 2x, 74.9 % in level flight). Everything else, the warm start included, is `depth`'s.
base: depth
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
