# A lost experiment's preset, not installed (it was src/dronerace/data/configs/train/): run it from the
# repository, `dronerace train --config experiments/configs/depth_block.yaml`.
# Stage 4 of the release before last (experiments/one_process/depth_block.pt; experiments/narratives.md, *The previous release:
# `depth_block`*), not in today's chain: `depth_close` where, in addition, each flown segment holds with
# probability 1/2 (times the curriculum's density scale) a blocker: a wall across the straight line
# between its two gates, between their bars (world.obstacles.blocker_share). The paper's generator
# never puts an obstacle on that line near a gate; hand-made slaloms (the hard `walls` track) do.
base: depth_close
env:
  world:
    obstacles:
      blocker_share: 0.5
run:
  iterations: 62               # ~15.5 min: the whole pipeline had to stay within 3 h (the measured run:
                               # 45 iterations, then --resume with run.iterations=62)
