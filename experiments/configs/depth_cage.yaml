# A lost experiment's preset, not installed (it was src/dronerace/data/configs/train/): run it from the
# repository, `dronerace train --config experiments/configs/depth_cage.yaml`.
# A stage-4 replacement, lost (experiments/narratives.md, *Cages and poles*): `depth_block` from the stage-3
# policy where, in addition, each gate sits inside a wireframe cage with probability 1/2 and has a
# pole 1.5-4 m behind it with probability 1/2, both times the curriculum's density scale
# (world.obstacles.dressing). Hand-made tracks put such obstacles right at a gate
# (wavy_eight_obstacles: 6 m cages with 1 m bars, 0.3 m poles), which the paper's generator never
# does. 55 iterations fit the 17.4 minutes that stages 1-3 of that chain left of the 3 h.
base: depth_block
env:
  world:
    obstacles:
      dressing:
        cage_share: 0.5
        pole_share: 0.5
run:
  iterations: 55
