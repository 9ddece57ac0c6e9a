#!/usr/bin/env bash
# The ablation of run.sh: the same compare without the loading critic (safety-sac+teacher: the same
# teacher transitions, recipe, acting threshold 0.95, shield settings and held-out episodes), its runs'
# proposals picked as they trained (the reward critic's gate, margin 0), so each row of run.sh's table has its twin
# without the +loading part.  Written after run.sh's result.  Run from the repository root; MAGRID
# overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/loading-ieee36
time $M compare --env ieee36 --teacher $E/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
  --methods safety-sac+teacher --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety \
  --shield-cost metric --out $E/without
