# A lost experiment's preset, not installed (it was src/dronerace/data/configs/train/): run it from the
# repository, `dronerace train --config experiments/configs/depth_ground.yaml`.
# A sixth stage, lost (experiments/narratives.md, *Gates near the ground*): the `depth_mix` policy fine-tuned
# on the same worlds with the ground brought closer (obstacles.ground_dist from (2, 5) m below the
# lowest gate's free sphere to (-1.5, 2.0) m, never above half that sphere): every earlier stage had
# the ground at least 3.4 m below the lowest gate, the hard tracks' gates stand 1.0-2.4 m above
# theirs, and `multistory` fails into the ground. Sized for two processes (RANKS=2 in scripts/stages.sh).
base: depth_mix
env:
  world:
    obstacles:
      ground_dist: [-1.5, 2.0]
policy:
  warm_start: experiments/two_process/stage5.pt   # the depth_mix run's last checkpoint
curriculum:
  start: 0.5                   # the depth_mix run ended at density 0.65
run:
  iterations: 60
