#!/usr/bin/env bash
# The loading critic's learning rate (issue #12), on ieee36, where the pure policy's bar (841.3) was
# missed by 0.7 steps at the runs' rate 3e-4 (../loading-ieee36/: 840.6 +- 8.0) and the prototype fitted
# without RL at 1e-3 played 851.1 (../loading-critic/).  Fixed before it ran (2026-12-25):
# - the recipe of ../loading-ieee36/ (its teacher data, 3 seeds x 10,000 grid steps, the last
#   checkpoint, acting from 0.95, shielded K = 16 as there) with sac.lr_loading = 1e-3: the loading
#   critic's own optimiser step, its head and its pass through the encoder, at the prototype's rate;
#   the other heads as before;
# - the gate margin chosen on 24 training episodes per run among 0, 0.02, 0.05, 0.1 (magrid compare
#   --choose, as ../loading-neurips/), and the same choice made for ../loading-ieee36/'s 3e-4 runs on the
#   same episodes (magrid choose, the same settings), which that compare had fixed at 0;
# - the learning rate: the one whose chosen setting survives longer on those training episodes (mean
#   over its 3 runs; SafetyCost on a tie).  Its held-out pure row is the figure; the other an ablation.
#   For 3e-4 the held-out row at its chosen margin is ../loading-ieee36/'s (margin 0) or, if another
#   margin is chosen, that margin played by magrid evaluate on the same held-out episodes.
# Run from the repository root after ../loading-ieee36/run.sh (its teacher data and runs); resumes
# what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
B=experiments/loading-ieee36
E=experiments/loading-lr-ieee36
mkdir -p $E
time $M compare --env ieee36 --teacher $B/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=1e-3 \
  --methods safety-sac+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety \
  --shield-cost metric --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/compare
R=$B/compare/runs/safety-sac+teacher+loading
time $M choose --env ieee36 --agent $R/seed-0,$R/seed-1,$R/seed-2 --episodes 24 --seed 0 --workers 2 \
  --set checkpoint=last --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=8 \
  --set shield_choice=safety --set shield_cost=metric --set shield=0 \
  --try gate_margin=0,0.02,0.05,0.1 --out $E/choose-3e-4
