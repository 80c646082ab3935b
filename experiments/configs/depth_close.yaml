# A lost experiment's preset, not installed (it was src/dronerace/data/configs/train/): run it from the
# repository, `dronerace train --config experiments/configs/depth_close.yaml`.
# Stage 4 of the release before `depth_block`'s (experiments/one_process/depth_close.pt; experiments/narratives.md, *Close
# obstacles and blockers, stage 4*), not in today's chain: stage 3 (`depth_long`) fine-tuned on worlds
# whose obstacles may stand right beside and behind the gates (extra clearance 0; the paper's generator
# keeps a sphere of gate diagonal + 1.0 m clear around each waypoint on level 4), on legs of 3-18 m
# (level 4: 6-18) and gates of 1.0-2.0 m (1.4-2.0), as the hard tracks have them.
base: depth_long
env:
  world:
    generator:
      r_range: [3.0, 18.0]
      size_range: [1.0, 2.0]
    obstacles:
      extra_clearance: 0.0
policy:
  warm_start: experiments/one_process/depth_stage3.pt   # the one-process stage 3 of that chain
run:
  iterations: 45               # ~15 min: the whole pipeline had to stay within 3 h
