#!/usr/bin/env bash
# Beside screen.sh's choice (run after it and held-all.sh; each step resumes what is done):
# 1. the choice without the screen (../choose-ieee36/run.sh's procedure: the first 45 augmented training
#    episodes as they come), then held out: the screen's effect on this grid, as an ablation;
# 2. the greedy expert on screen.sh's 360 screened episodes, to see where acting changes the outcome
#    (an analysis: no choice is made from it here).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
C=experiments/choose-neurips
runs=$(ls -d $C/ours/runs/ours+teacher/seed-* | paste -sd,)
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
time $M choose --env ieee36-neurips --agent "$runs" --episodes 45 --workers 2 $AUG \
  --try act_rho=null,0.95 --try gate=reward,actor --try gate_margin=0,1 --out $C/unscreened
[ -f $C/held-unscreened/results.json ] || time $M evaluate --env ieee36-neurips --agent "$runs" --episodes 9 \
  --workers 2 --acting $C/unscreened --out $C/held-unscreened
[ -f $C/greedy-screen/results.json ] || time $M evaluate --env ieee36-neurips --agent greedy --episodes 360 \
  --set split=train $AUG --workers 2 --out $C/greedy-screen
