# A lost experiment's preset, not installed (it was src/dronerace/data/configs/train/): run it from the
# repository, `dronerace train --config experiments/configs/depth_mix.yaml`.
# A fifth stage, lost (experiments/narratives.md, *Two processes on two cores*): the two-process `depth_block`
# policy fine-tuned on the `depth_block` worlds where half the envs (per track) draw a tight segment
# instead (world.generator.mix: legs of 3-8 m, turns up to ±90°, climbs up to ±0.8 rad, normals up to
# 0.8 rad oblique), the geometry of the hard tracks' gate sequences; the other half keeps stage 4's,
# so that the long segments are not displaced (a fine-tuning on the tight ranges alone forgot them:
# experiments/narratives.md, *Where the hard tracks fail*). Sized for two processes (RANKS=2 in
# scripts/stages.sh: 8-13 s per iteration on two cores in the measured run).
base: depth_block
env:
  world:
    generator:
      mix:
        share: 0.5
policy:
  warm_start: experiments/two_process/stage4.pt   # the two-process depth_block run's last checkpoint
run:
  iterations: 150
