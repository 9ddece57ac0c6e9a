#!/usr/bin/env bash
# The loading critic as a head of the runs' model (issue #12): safety-sac+teacher+loading on
# ieee36-neurips, 3 seeds x 10,000 grid steps, pure and shielded, beside doing nothing, reconnect and
# greedy on the same held-out episodes.  Fixed before it ran:
# - the recipe of ../parts-ieee36-neurips/ (40 teacher episodes, danger 0.85, teacher.imitate_rho 1.0,
#   the last checkpoint), its teacher data made again with --all-candidates (the same transitions,
#   field for field, plus every legal joint action's simulated max loading);
# - acting from max loading 0.95 (the grid's danger threshold; ../loading-critic/'s prototype);
# - the gate margin chosen by the compare on 24 training episodes per run among 0, 0.02, 0.05, 0.1
#   (the rule: longest mean survival), the row +chosen; margin 0 is the base row;
# - shielded (K = 16) as ../parts-ieee36-neurips/ (its settings chosen there on training episodes),
#   the candidates the critic ranks now ranked by the loading critic (gate loading).
# Without the loading critic: ../parts-ieee36-neurips/'s safety-sac+teacher rows (the same episodes,
# references and recipe).  Run from the repository root; resumes what is done; MAGRID overrides.
# (sac.lr_loading 3e-4: these runs trained before the +loading variant took 1e-3, 2026-12-25)
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/loading-neurips
mkdir -p $E
time $M teach --env ieee36-neurips --episodes 40 --danger-rho 0.85 --workers 2 --all-candidates \
  --out $E/teach
time $M compare --env ieee36-neurips --teacher $E/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=3e-4 \
  --methods safety-sac+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/compare
