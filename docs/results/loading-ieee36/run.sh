#!/usr/bin/env bash
# The loading critic as a head of the runs' model (issue #12) on ieee36: safety-sac+teacher+loading,
# 3 seeds x 10,000 grid steps, pure and shielded, beside doing nothing, reconnect and greedy on the same
# held-out episodes.  Fixed before it ran:
# - the recipe of ../dagger-ieee36/'s expert step (300 teacher episodes, seed 3000, danger 0.85,
#   teacher.imitate_rho 1.0, the last checkpoint), its teacher data made again with --all-candidates
#   (the same transitions plus every legal joint action's simulated max loading: ../loading-critic/'s
#   prototype needed the 300 episodes on this grid; 40 harmed);
# - acting from max loading 0.95 (the grid's danger threshold, the prototype's);
# - gate margin 0: the prototype's choice on this grid's training episodes with the same 300-episode
#   data (24 episodes, seed 2000, among 0, 0.02, 0.05, 0.1; 0 and 0.02 tied); not chosen again here, to
#   fit the session (../loading-neurips/ chooses it in its compare);
# - shielded (K = 16) as ../parts-ieee36/ (its settings chosen on training episodes), the candidates
#   the critic ranks now ranked by the loading critic.
# Without the loading critic: ../dagger-ieee36/'s expert step (safety-sac+teacher on the same transitions,
# the same recipe and episodes).  Run from the repository root; resumes what is done; MAGRID overrides.
# (sac.lr_loading 3e-4: these runs trained before the +loading variant took 1e-3, 2026-12-25)
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/loading-ieee36
mkdir -p $E
time $M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 --workers "${TEACH_WORKERS:-2}" \
  --all-candidates --out $E/teach
time $M compare --env ieee36 --teacher $E/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=3e-4 \
  --methods safety-sac+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety \
  --shield-cost metric --out $E/compare
