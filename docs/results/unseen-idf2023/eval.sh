#!/usr/bin/env bash
# The two safety-sac runs run.sh finished, evaluated pure (K = 0) and shielded (K = 16) on the
# held-out episodes, every acting option at the runs' defaults, then the DC screen's share as an
# ablation (run after run.sh was stopped; README.md).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
R=experiments/unseen/compare-idf/runs/safety-sac
for K in 0 16; do
  time $M evaluate --env "$IDF" --agent $R/seed-0,$R/seed-1 --shield $K --episodes 3 --seed 0 --workers 2 \
    --out experiments/unseen/eval-k$K
done
# the ablation: 8 of the 16 from the DC screen (the runs recorded the old default, 0)
time $M evaluate --env "$IDF" --agent $R/seed-0,$R/seed-1 --shield 16 --set shield_screen=8 --episodes 3 --seed 0 \
  --workers 2 --out experiments/unseen/eval-k16-screen8
