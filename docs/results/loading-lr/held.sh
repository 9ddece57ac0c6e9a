#!/usr/bin/env bash
# run.sh's protocol, last step: the 3e-4 runs of ../loading-ieee36/ held out at the gate margin their
# training episodes chose (choose-3e-4: 0.1), on the compare's 9 held-out episodes (seeds 0-8); and,
# as a check that this reproduces the compare, seed 0 at margin 0 (the compare's 834.2).  From the root.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/loading-lr-ieee36
R=experiments/loading-ieee36/compare/runs/safety-sac+teacher+loading
for s in 0 1 2; do
  [ -f $E/held-3e-4/seed-$s/results.json ] || $M evaluate --env ieee36 --agent $R/seed-$s --episodes 9 \
    --seed 0 --workers 2 --acting $E/choose-3e-4 --out $E/held-3e-4/seed-$s
done
[ -f $E/held-3e-4/check/results.json ] || $M evaluate --env ieee36 --agent $R/seed-0 --episodes 9 --seed 0 \
  --workers 2 --acting $E/choose-3e-4 --set gate_margin=0 --out $E/held-3e-4/check
