#!/usr/bin/env bash
# The loading critic on ieee118 (issue #12), as ../loading-ieee36/ and ../loading-neurips/: the recipe
# of ../blind-ieee118/ (200 teacher episodes, seed 3000, the grid's danger threshold 0.99, 3 seeds x
# 10,000 grid steps, the last checkpoint), its teacher
# data made again with --all-candidates (2,221 joint actions: about an hour on 2 cores), acting from
# 0.99, the gate margin chosen on 24 training episodes per run, shielded (K = 16) as ../parts-ieee118/.
# Without the loading critic: ../parts-ieee118/'s safety-sac+teacher rows.  Run from the repository
# root; each step resumes what is done (the teacher data episode by episode); MAGRID overrides.
# (sac.lr_loading 3e-4: these runs trained before the +loading variant took 1e-3, 2026-12-25)
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/loading-ieee118
mkdir -p $E
time $M teach --env ieee118 --episodes 200 --seed 3000 --workers "${TEACH_WORKERS:-2}" --all-candidates \
  --out $E/teach
[ -n "${TEACH_ONLY:-}" ] && exit 0
time $M compare --env ieee118 --teacher $E/teach --seeds 3 --steps 10000 --checkpoint last \
  --set eval.every=0 --set sac.lr_loading=3e-4 --methods safety-sac+teacher+loading \
  --references do-nothing,reconnect,greedy \
  --workers 2 --shields 0,16 --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/compare
