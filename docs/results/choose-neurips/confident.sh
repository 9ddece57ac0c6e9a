#!/usr/bin/env bash
# `magrid choose --rule confident` (a candidate displaces the runs' own setting only with a lead beyond
# noise on the same run-episodes) on screen.sh's and ablations.sh's finished choices, playing nothing
# (../choose-ieee36/rerule.py copies their evaluations), then held out with each choice.  The rule was
# written after held-all.sh's held-out numbers, on seeing that screen.sh's choice turned on one
# run-episode of 135: an ablation of the rule here, not a blind choice.  Run after screen.sh and
# ablations.sh; each step resumes what is done.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
C=experiments/choose-neurips
runs=$(ls -d $C/ours/runs/ours+teacher/seed-* | paste -sd,)
for set in screened unscreened; do
  .venv/bin/python docs/results/choose-ieee36/rerule.py $C/$set $C/$set-confident confident
  [ -f $C/held-$set-confident/results.json ] || time $M evaluate --env ieee36-neurips --agent "$runs" \
    --episodes 9 --workers 2 --acting $C/$set-confident --out $C/held-$set-confident
done
