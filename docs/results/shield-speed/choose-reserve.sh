#!/usr/bin/env bash
# issue #12: the reserve (shield_unsafe 0 or 128) chosen on ieee36-neurips *training* episodes, for the
# runs of neurips.sh (safety-sac+teacher, 3 seeds, last.pt, the shield acting where keep overloads).
# Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
runs=$(ls -d experiments/fc-ieee36-neurips/runs/safety-sac+teacher/seed-* | paste -sd,)
for unsafe in 0 128; do
  $M evaluate --env ieee36-neurips --agent $runs --episodes 27 --checkpoint last --shield 16 --workers 2 \
    --set split=train --set shield_act_rho=1.0 --set shield_screen=8 --set shield_unsafe=$unsafe \
    --out experiments/shield-choice-neurips/unsafe$unsafe
done
