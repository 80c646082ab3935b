# Shared by the training-pipeline scripts (sourced, not run): `stage NAME CONFIG [overrides...]`
# trains one stage in "$runs/NAME" with `dronerace train --config CONFIG --seed 0`, or resumes it
# (--resume) when it already holds checkpoints; a finished stage returns at once.
# Needs $runs (the pipeline's runs directory); the CLI is $DRONERACE (default .venv/bin/dronerace).
# RANKS=N (default 1) trains every stage with torchrun on N CPU processes (one torch thread each),
# each with 1/N of the preset's envs and minibatch: the same samples per iteration, N cores
# (docs/learning.md, "Two processes on two cores"). A run resumes with the RANKS it started with.
dronerace=${DRONERACE:-.venv/bin/dronerace}
python=${PYTHON:-.venv/bin/python}

train() {  # train ARGS...: `dronerace train ARGS`, on $RANKS torchrun processes when RANKS > 1
  if [ "${RANKS:-1}" -gt 1 ]; then
    OMP_NUM_THREADS=1 "$python" -m torch.distributed.run --standalone --nproc_per_node="$RANKS" \
      -m dronerace.cli train "$@"
  else
    "$dronerace" train "$@"
  fi
}

split() {  # split CONFIG: the per-rank num_envs and ppo.minibatch_size overrides (nothing for one rank)
  [ "${RANKS:-1}" -gt 1 ] || return 0
  "$python" - "$1" "$RANKS" <<'EOF'
import sys
from dronerace.errors import ConfigError
from dronerace.learn.config import load_train_cfg, per_rank_overrides
name, ranks = sys.argv[1], int(sys.argv[2])
try:
    print(" ".join(per_rank_overrides(load_train_cfg(name), name, ranks)))
except ConfigError as e:
    sys.exit(f"RANKS={ranks}: {e}")
EOF
}

stage() {
  local dir="$runs/$1" config=$2 per_rank
  shift 2
  if [ -d "$dir/checkpoints" ] && [ -n "$(ls -A "$dir/checkpoints")" ]; then
    train --resume "$dir" run.progress_bar=false
  else
    per_rank=$(split "$config")
    # shellcheck disable=SC2086  # two overrides, or none
    train --config "$config" --run-dir "$dir" --seed 0 run.progress_bar=false $per_rank "$@"
  fi
}

newest() {  # newest STAGE: the stage's newest checkpoint
  ls "$runs/$1/checkpoints"/model_*.pt | sort | tail -1
}
