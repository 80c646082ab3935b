#!/usr/bin/env bash
# Full suites of one policy for issue 34, pooled over spawn seeds 0-2 by compare.py: the structured
# suite (20 episodes per track), the hard suite (100), the levels (seed 0: all four levels, full
# suite; seeds 1-2: level 4) and the named tracks (seed 0). Two lanes of one torch thread each.
# Writes experiments/structured/eval/NAME-{structured,hard,levels,tracks}-sS.json (the summaries).
# Usage: experiments/structured/eval_chain.sh POLICY NAME [RUNS_DIR]
set -euo pipefail
cd "$(dirname "$0")/../.."
policy=$1 name=$2 runs=${3:-runs/structured/eval}
dronerace=${DRONERACE:-.venv/bin/dronerace}
dest=experiments/structured/eval
one() {  # one SUITE SEED ARGS...
  local suite=$1 seed=$2 out="$runs/$name-$1-s$2"
  shift 2
  [ -f "$dest/$name-$suite-s$seed.json" ] && return 0
  "$dronerace" eval --policy "$policy" --seed "$seed" --out "$out" --threads 1 "$@" > "$out.log" 2>&1
  cp "$out/summary.json" "$dest/$name-$suite-s$seed.json"
}
mkdir -p "$runs" "$dest"
(one levels 0 --suite levels; one structured 1 --suite structured --episodes 20
 one hard 1 --suite hard; one levels 2 --level 4) &
(one structured 0 --suite structured --episodes 20; one hard 0 --suite hard; one tracks 0 --suite tracks
 one structured 2 --suite structured --episodes 20; one hard 2 --suite hard; one levels 1 --level 4) &
wait
