#!/usr/bin/env bash
# ours+teacher+loading on the recipe the training episodes chose for safety-sac on ieee36-neurips
# (run-buffer.sh: the 160 teacher episodes in a replay buffer that holds every decision).  run-ours.sh
# (the same data in the 5,000-transition buffer, which drops the first 4,255 decisions) is left unrun:
# run-buffer.sh showed that buffer loses on the training episodes.  Written and committed before this
# ran (2026-12-25, fifth session), after run-buffer.sh's and ../dagger-loading-neurips/'s figures.
# Fixed before it ran:
# - run-ours.sh's compare unchanged but for --set sac.buffer_size=9255 (../loading-ours/run.sh's
#   recipe: ours+teacher+loading, Safety-SAC and the embedded LLM refiner beside the loading critic,
#   sac.lr_loading 1e-3, 3 seeds x 10,000 grid steps, the last checkpoint, acting from 0.95, shielded
#   K = 16 with the same settings);
# - the gate margin chosen on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1;
# - the data: these runs' chosen setting against ../loading-ours/'s 40-episode runs on those training
#   episodes (433.74 at margin 0, choice-ieee36-neurips.md there; SafetyCost on a tie).  The one that
#   survives longer gives ours's ieee36-neurips rows; the other is an ablation.
# Run from the repository root after run.sh's teacher data; resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/teacher-size-neurips
time $M compare --env ieee36-neurips --teacher $E/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=1e-3 \
  --set sac.buffer_size=9255 \
  --methods ours+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/ours-buffer
