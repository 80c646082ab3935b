#!/usr/bin/env bash
# Reproduce the shipped obstacle-aware policy end to end (docs/recipes.md, recipe "flat depth"):
#   stage 1: `state` preset, seed 0  -> the state policy (policies/state_obstacle_free.pt), ~26 min
#   stage 2: `depth` preset, warm-started from stage 1            -> policies/depth_stage2.pt
#   stage 3: `depth_long` preset, warm-started from stage 2       -> policies/depth_stage3.pt
#   stage 4: `depth_block` preset, warm-started from stage 3      -> the shipped depth policy
# Re-running the script after an interruption resumes the stage it was in (--resume); a finished
# stage is skipped. Usage: scripts/train_shipped.sh [RUNS_DIR] [extra overrides for stages 2-4 ...]
# RANKS=2 scripts/train_shipped.sh ... runs every stage as two torchrun processes of half the envs
# (scripts/stages.sh); stages 2-4 so took 51 + 26 + 15 min (docs/recipes.md, *Two processes on two
# cores*; stage 1 was not run so). A stage resumes with the RANKS it started with.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/shipped}
shift || true
. scripts/stages.sh

stage state state
state_ckpt=$(newest state)
stage depth depth "policy.warm_start=$state_ckpt" "$@"
depth_ckpt=$(newest depth)
stage depth_long depth_long "policy.warm_start=$depth_ckpt" "$@"
long_ckpt=$(newest depth_long)
stage depth_block depth_block "policy.warm_start=$long_ckpt" "$@"
echo "shipped policy candidate: $(newest depth_block)"
