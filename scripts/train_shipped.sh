#!/usr/bin/env bash
# Reproduce the shipped obstacle-aware policy end to end (docs/recipes.md, *The recipe that ships*):
#   stage 1: `state` preset, seed 0, one process -> the state policy (shipped as `shipped:state`), ~26 min
#   stage 2: `depth` preset, warm-started from stage 1       -> `shipped:depth`, ~51 min
#   stage 3: `depth_long` preset, warm-started from stage 2  -> `shipped:depth_long`, ~26 min
#   stage 4: `depth_union_wide` preset (trunk widened to 512-256-128-64), warm-started from stage 3
#            -> the shipped policy (`shipped`), ~77 min
# (The shipped checkpoints are package data, src/dronerace/data/policies/{state,depth,depth_long,shipped}.pt;
# each preset warm-starts from the shipped stage before it, this script from its own run's stage instead.)
# Stages 2-4 run as RANKS torchrun processes of 1/RANKS of the envs each (default 2, as measured;
# scripts/stages.sh), stage 1 as one. A stage resumes with the RANKS it started with.
# Re-running the script after an interruption resumes the stage it was in (--resume); a finished
# stage is skipped. Usage: scripts/train_shipped.sh [RUNS_DIR] [extra overrides for stages 2-4 ...]
# The previous release's chain (stage 4 `depth_block`, every stage one process, 178 min) is
# experiments/narratives.md, *The previous release*.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/shipped}
shift || true
. scripts/stages.sh
ranks=${RANKS:-2}

RANKS=1 stage state state
state_ckpt=$(newest state)
RANKS=$ranks stage depth depth "policy.warm_start=$state_ckpt" "$@"
depth_ckpt=$(newest depth)
RANKS=$ranks stage depth_long depth_long "policy.warm_start=$depth_ckpt" "$@"
long_ckpt=$(newest depth_long)
RANKS=$ranks stage depth_union_wide depth_union_wide "policy.warm_start=$long_ckpt" "$@"
echo "shipped policy candidate: $(newest depth_union_wide)"
