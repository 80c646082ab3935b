#!/usr/bin/env bash
# Stages 3-5 and 4b of the structured chain (issue 34), from this folder's stage-2 checkpoint
# (stage2_structured.pt): the shipped chain's stages 3 and 4 with the kinds and 4x depth of
# `depth_structured`, then stage 5 (stage 4 on denser worlds, the kinds' shares halved); two
# processes each (scripts/stages.sh). Re-running resumes the stage it was in.
# Usage: experiments/structured/train_chain.sh [RUNS_DIR] [FIRST_STAGE]  (5: stage 5 alone, 4b: stage 4b
# alone, a new run warm-started from the committed stage-4 checkpoint at density 0.80; 4+: stage 4
# itself resumed from that checkpoint, its optimizer and curriculum included, to iteration 390)
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-runs/structured}
here=experiments/structured
. scripts/stages.sh
export RANKS=${RANKS:-2}
first=${2:-3}
if [ "$first" = 4+ ]; then  # the committed files of stage 4's run are a run directory again
  dir=$runs/stage4_resumed
  if [ ! -d "$dir" ]; then
    mkdir -p "$dir/checkpoints"
    for f in config.yaml meta.json progress.jsonl; do cp "$here/stage4_structured.$f" "$dir/$f"; done
    cp "$here/stage4_structured.pt" "$dir/checkpoints/model_000270.pt"
  fi
  train --resume "$dir" run.iterations=390 run.progress_bar=false
  echo "stage 4, longer: $(newest stage4_resumed)"
  exit 0
fi
if [ "$first" = 4b ]; then
  stage depth_union_wide_structured_more "$here/configs/depth_union_wide_structured_more.yaml" \
    "policy.warm_start=$here/stage4_structured.pt"
  echo "stage 4b: $(newest depth_union_wide_structured_more)"
  exit 0
fi
if [ "$first" -le 4 ]; then
  stage depth_long_structured "$here/configs/depth_long_structured.yaml" "policy.warm_start=$here/stage2_structured.pt"
  stage depth_union_wide_structured "$here/configs/depth_union_wide_structured.yaml" \
    "policy.warm_start=$(newest depth_long_structured)"
  stage4=$(newest depth_union_wide_structured)
else
  stage4=$here/stage4_structured.pt
fi
echo "stage 4: $stage4"
stage depth_union_wide_structured_dense "$here/configs/depth_union_wide_structured_dense.yaml" \
  "policy.warm_start=$stage4"
echo "stage 5: $(newest depth_union_wide_structured_dense)"
