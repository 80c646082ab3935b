#!/usr/bin/env bash
# Reproduce the shipped obstacle-aware policy end to end (docs/recipes.md, *The recipe that ships*):
#   stage 1: `state` preset, seed 0, one process -> the state policy (`shipped:state`), ~26 min
#   stage 2: `depth_structured`, from stage 1      -> `shipped:depth_structured`, ~42 min
#   stage 3: `depth_long_structured`, from stage 2 -> `shipped:depth_long_structured`, ~36 min
#   stage 4: `depth_union_wide_structured` (trunk widened to 512-256-128-64), from stage 3
#            -> `shipped:depth_union_wide_structured`, ~75 min
#   stage 5: `depth_union_wide_structured_dense`, from stage 4 -> `shipped:depth_union_wide_structured_dense`, ~26 min
#   then:    `dronerace interpolate` of stages 4 and 5 at alpha 0.5 -> the shipped policy (`shipped`)
# Stages 2-5 draw the structured segment kinds on part of the tracks and render the depth at 4x.
# (The shipped checkpoints are package data, src/dronerace/data/policies/; each preset warm-starts from
# the shipped stage before it, this script from its own run's stage instead.)
# Stages 2-5 run as RANKS torchrun processes of 1/RANKS of the envs each (default 2, as measured;
# scripts/stages.sh), stage 1 as one. A stage resumes with the RANKS it started with.
# Re-running the script after an interruption resumes the stage it was in (--resume); a finished
# stage is skipped. Usage: scripts/train_shipped.sh [RUNS_DIR] [extra overrides for stages 2-5 ...]
# The previous release's chain (state -> depth -> depth_long -> depth_union_wide, 179.9 min) is in
# docs/recipes.md, *The previous release*.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/shipped}
shift || true
. scripts/stages.sh
ranks=${RANKS:-2}

RANKS=1 stage state state
previous=$(newest state)
for preset in depth_structured depth_long_structured depth_union_wide_structured depth_union_wide_structured_dense; do
  RANKS=$ranks stage "$preset" "$preset" "policy.warm_start=$previous" "$@"
  previous=$(newest "$preset")
done
"$dronerace" interpolate "$(newest depth_union_wide_structured)" "$previous" --alpha 0.5 \
  --out "$runs/shipped.pt"
echo "shipped policy candidate: $runs/shipped.pt"
