#!/usr/bin/env bash
# ours+teacher+loading on run.sh's 160-episode teacher data (issue #12 asks for ours as well as
# safety-sac), written and committed before any held-out figure of run.sh was seen (2026-12-25, fourth
# session; run.sh's runs were training).  Fixed before it ran:
# - ../loading-ours/run.sh's ieee36-neurips recipe unchanged but for the data (ours+teacher+loading,
#   Safety-SAC and the embedded LLM refiner beside the loading critic, sac.lr_loading 1e-3, 3 seeds x
#   10,000 grid steps, the last checkpoint, acting from 0.95, shielded K = 16 with the same settings);
# - the gate margin chosen on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1;
# - the data size: the one whose chosen setting survives longer on those training episodes for ours
#   (against ../loading-ours/'s 40-episode runs, choice-ieee36-neurips.md there, the same episodes and
#   code; SafetyCost on a tie).  Its held-out rows are the figures; the other an ablation.
# Run from the repository root after run.sh's teacher data; resumes what is done; MAGRID overrides.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/teacher-size-neurips
time $M compare --env ieee36-neurips --teacher $E/teach --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.lr_loading=1e-3 \
  --methods ours+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/ours
