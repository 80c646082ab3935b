# A lost experiment's preset, not installed (it was src/dronerace/data/configs/train/): run it from the
# repository, `dronerace train --config experiments/configs/depth_slalom.yaml`.
# A stage-5 attempt, lost (experiments/narratives.md, *Slaloms, a stage-5 attempt*): the `depth_block` policy
# fine-tuned on random slaloms: legs of 3-6 m, the next gate up to 0.6 rad (34 deg) oblique to the
# path, and a blocker across the straight line of every flown segment (times the curriculum's
# density scale), in the `depth_block` worlds otherwise. The hard `walls` track is such a slalom
# (4 m legs, gates 30 deg oblique, a wall on every line); stage 4's legs of 3-18 m rarely are.
base: depth_block
env:
  world:
    generator:
      r_range: [3.0, 6.0]
      gamma_range: [0.0, 0.6]
    obstacles:
      blocker_share: 1.0
policy:
  warm_start: experiments/one_process/depth_block.pt   # the one-process depth_block stage 4 (the release before last)
run:
  iterations: 60
