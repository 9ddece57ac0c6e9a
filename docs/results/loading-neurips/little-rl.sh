#!/usr/bin/env bash
# An ablation of run.sh (written after its held-out result: the pure policy survived less than
# ../loading-critic/'s prototype, fitted without RL): the same recipe with 1,000 grid steps instead of
# 10,000, so the loading critic's encoder is moved by little RL after the teacher's pre-training.  Pure
# only, margin 0 (run.sh's choice), on both grids.  Run from the repository root; MAGRID overrides.
# (sac.lr_loading 3e-4: these runs trained before the +loading variant took 1e-3, 2026-12-25)
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
for grid in ieee36-neurips ieee36; do
  case $grid in
    ieee36-neurips) T=experiments/loading-neurips/teach E=experiments/loading-neurips/little-rl ;;
    ieee36) T=experiments/loading-ieee36/teach E=experiments/loading-ieee36/little-rl ;;
  esac
  time $M compare --env $grid --teacher $T --seeds 3 --steps 1000 --danger-rho 0.85 \
    --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=3e-4 \
    --methods safety-sac+teacher+loading --references do-nothing,greedy --workers 2 \
    --act-rho 0.95 --shields 0 --out $E
done
