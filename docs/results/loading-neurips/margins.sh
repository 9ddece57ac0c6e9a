#!/usr/bin/env bash
# An ablation of run.sh, after its result: its runs held out at every margin its training episodes
# weighed (0.02, 0.05, 0.1; 0 was chosen and is run.sh's row), pure.  Not a choice: the figure stays
# run.sh's.  Run from the repository root; MAGRID overrides.
# (sac.lr_loading 3e-4: these runs trained before the +loading variant took 1e-3, 2026-12-25)
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
X=experiments/loading-neurips
source "$(dirname "$0")/../shield-cost/held.sh"  # held SOURCE NAME [flags]: the runs and references
for margin in 0.02 0.05 0.1; do
  held $X/compare margin-$margin --env ieee36-neurips --teacher $X/teach --seeds 3 --steps 10000 \
    --danger-rho 0.85 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
    --set sac.lr_loading=3e-4 \
    --methods safety-sac+teacher+loading --act-rho 0.95 --shields 0 --gate-margin $margin
done
