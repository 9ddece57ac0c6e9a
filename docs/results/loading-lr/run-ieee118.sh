#!/usr/bin/env bash
# The loading critic's learning rate on ieee118 (issue #12), as run.sh and run-neurips.sh; written and
# committed before it ran (2026-12-25), after those two had chosen 1e-3 and the +loading variant took it.
# Fixed before it ran:
# - the recipe of ../loading-ieee118/ (its teacher data, 3 seeds x 10,000 grid steps, the grid's danger
#   threshold 0.99, the last checkpoint, shielded K = 16 as there) with sac.lr_loading = 1e-3;
# - the gate margin chosen on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1, as
#   ../loading-ieee118/'s compare chose it for the 3e-4 runs (258.81 at margin 0 there);
# - the learning rate: the one whose chosen setting survives longer on those training episodes (mean
#   over its 3 runs; SafetyCost on a tie).  Its held-out rows are the figures; the other an ablation.
# Run from the repository root after ../loading-ieee118/run.sh; resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
B=experiments/loading-ieee118
E=experiments/loading-lr-ieee118
mkdir -p $E
time $M compare --env ieee118 --teacher $B/teach --seeds 3 --steps 10000 --checkpoint last \
  --set eval.every=0 --set sac.lr_loading=1e-3 --methods safety-sac+teacher+loading \
  --references do-nothing,reconnect,greedy \
  --workers 2 --shields 0,16 --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/compare
