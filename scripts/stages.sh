# Shared by the training-pipeline scripts (sourced, not run): `stage NAME CONFIG [overrides...]`
# trains one stage in "$runs/NAME" with `dronerace train --config CONFIG --seed 0`, or resumes it
# (--resume) when it already holds checkpoints; a finished stage returns at once.
# Needs $runs (the pipeline's runs directory); the CLI is $DRONERACE (default .venv/bin/dronerace).
dronerace=${DRONERACE:-.venv/bin/dronerace}

stage() {
  local dir="$runs/$1" config=$2
  shift 2
  if [ -d "$dir/checkpoints" ] && [ -n "$(ls -A "$dir/checkpoints")" ]; then
    "$dronerace" train --resume "$dir" run.progress_bar=false
  else
    "$dronerace" train --config "$config" --run-dir "$dir" --seed 0 run.progress_bar=false "$@"
  fi
}

newest() {  # newest STAGE: the stage's newest checkpoint
  ls "$runs/$1/checkpoints"/model_*.pt | sort | tail -1
}
