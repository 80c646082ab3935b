#!/usr/bin/env bash
# Stages 3-4 of the structured chain (issue 34): the shipped chain's stages 3 and 4 with the kinds and
# 4x depth of `depth_structured`, from this folder's stage-2 checkpoint (stage2_structured.pt), two
# processes each (scripts/stages.sh). Re-running resumes the stage it was in.
# Usage: experiments/structured/train_chain.sh [RUNS_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-runs/structured}
here=experiments/structured
. scripts/stages.sh
export RANKS=${RANKS:-2}
stage depth_long_structured "$here/configs/depth_long_structured.yaml" "policy.warm_start=$here/stage2_structured.pt"
stage depth_union_wide_structured "$here/configs/depth_union_wide_structured.yaml" \
  "policy.warm_start=$(newest depth_long_structured)"
echo "stage 4: $(newest depth_union_wide_structured)"
