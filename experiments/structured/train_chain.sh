#!/usr/bin/env bash
# Stages 3-5 and 4b of the structured chain (issue 34), from the packaged stage 2
# (shipped:depth_structured): the previous release's stages 3 and 4 with the kinds and 4x depth of
# `depth_structured`, then stage 5 (stage 4 on denser worlds, the kinds' shares halved); two
# processes each (scripts/stages.sh). Re-running resumes the stage it was in. The shipped chain,
# these stages and the interpolation of 4 and 5, is scripts/train_shipped.sh.
# Usage: experiments/structured/train_chain.sh [RUNS_DIR] [FIRST_STAGE]  (5: stage 5 alone, 4b: stage 4b
# alone, a new run warm-started from the packaged stage-4 checkpoint at density 0.80; 4+: stage 4
# itself resumed from that checkpoint, its optimizer and curriculum included, to iteration 390)
set -euo pipefail
cd "$(dirname "$0")/../.."
runs=${1:-runs/structured}
here=experiments/structured
pkg=src/dronerace/data/policies
. scripts/stages.sh
export RANKS=${RANKS:-2}
first=${2:-3}
if [ "$first" = 4+ ]; then  # the committed files of stage 4's run are a run directory again
  dir=$runs/stage4_resumed
  if [ ! -d "$dir" ]; then
    mkdir -p "$dir/checkpoints"
    cp "$pkg/depth_union_wide_structured.config.yaml" "$dir/config.yaml"
    cp "$here/stage4_structured.meta.json" "$dir/meta.json"
    cp policies/two_process/depth_union_wide_structured.progress.jsonl "$dir/progress.jsonl"
    cp "$pkg/depth_union_wide_structured.pt" "$dir/checkpoints/model_000270.pt"
  fi
  train --resume "$dir" run.iterations=390 run.progress_bar=false
  echo "stage 4, longer: $(newest stage4_resumed)"
  exit 0
fi
if [ "$first" = 4b ]; then
  stage depth_union_wide_structured_more "$here/configs/depth_union_wide_structured_more.yaml" \
    "policy.warm_start=shipped:depth_union_wide_structured"
  echo "stage 4b: $(newest depth_union_wide_structured_more)"
  exit 0
fi
if [ "$first" -le 4 ]; then
  stage depth_long_structured depth_long_structured "policy.warm_start=shipped:depth_structured"
  stage depth_union_wide_structured depth_union_wide_structured \
    "policy.warm_start=$(newest depth_long_structured)"
  stage4=$(newest depth_union_wide_structured)
else
  stage4=shipped:depth_union_wide_structured
fi
echo "stage 4: $stage4"
stage depth_union_wide_structured_dense depth_union_wide_structured_dense \
  "policy.warm_start=$stage4"
echo "stage 5: $(newest depth_union_wide_structured_dense)"
