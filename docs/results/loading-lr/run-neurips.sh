#!/usr/bin/env bash
# The loading critic's learning rate on ieee36-neurips (issue #12), as run.sh does on ieee36; written
# and committed before either ran (2026-12-25).  Fixed before it ran:
# - the recipe of ../loading-neurips/ (its 40-episode teacher data, 3 seeds x 10,000 grid steps, the
#   last checkpoint, acting from 0.95, shielded K = 16 as there) with sac.lr_loading = 1e-3;
# - the gate margin chosen on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1, as
#   ../loading-neurips/'s compare chose it for the 3e-4 runs (348.39 at margin 0 there);
# - the learning rate: the one whose chosen setting survives longer on those training episodes (mean
#   over its 3 runs; SafetyCost on a tie).  Its held-out rows are the figures; the other an ablation.
# Run from the repository root after ../loading-neurips/run.sh; resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
B=experiments/loading-neurips
E=experiments/loading-lr-neurips
mkdir -p $E
time $M compare --env ieee36-neurips --teacher $B/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=1e-3 \
  --methods safety-sac+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/compare
