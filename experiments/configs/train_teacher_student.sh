#!/usr/bin/env bash
# Needs the code at commit d7b7d38b6219 to run (`git checkout d7b7d38b6219`): dagger.* is retired.
# (It was scripts/train_teacher_student.sh.)
# The teacher -> student recipe end to end (docs/recipes.md, *Teacher and student*; not the shipped
# policy's recipe):
#   stage 1: `state` preset, seed 0  -> the state policy (policies/state_obstacle_free.pt), ~26 min
#   stage 2: `teacher` preset, warm-started from stage 1: PPO on the privileged geometry, no camera
#   stage 3: `student` preset, warm-started from stage 1: DAgger on stage 2's labels, flat depth
# Re-running the script after an interruption resumes the stage it was in (--resume); a finished
# stage is skipped. Usage: scripts/train_teacher_student.sh [RUNS_DIR] [extra overrides for stages 2-3 ...]
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/teacher_student}
shift || true
. scripts/stages.sh

stage state state
state_ckpt=$(newest state)
stage teacher teacher "policy.warm_start=$state_ckpt" "$@"
teacher_ckpt=$(newest teacher)
stage student student "policy.warm_start=$state_ckpt" "dagger.teacher=$teacher_ckpt" "$@"
echo "student: $(newest student)"
