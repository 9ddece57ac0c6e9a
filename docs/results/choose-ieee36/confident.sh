#!/usr/bin/env bash
# `magrid choose --rule confident` on screen.sh's finished choice (and ours-screen.sh's where it exists),
# playing nothing (rerule.py copies the evaluations), then held out with each choice.  The rule was
# written after ../choose-neurips/'s held-out numbers: an ablation of the rule, not a blind choice.  Run
# after screen.sh; each step resumes what is done.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
X=experiments/dagger-ieee36
C=experiments/choose-ieee36
for set in screened ours-screened; do
  [ -f $C/$set/choice.yaml ] || continue
  if [ $set = screened ]; then
    runs=$(ls -d $X/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
  else
    runs=$(ls -d $C/ours/runs/ours+teacher/seed-* | paste -sd,)
  fi
  .venv/bin/python docs/results/choose-ieee36/rerule.py $C/$set $C/$set-confident confident
  [ -f $C/held-$set-confident/results.json ] || time $M evaluate --env ieee36 --agent "$runs" \
    --episodes 9 --workers 2 --acting $C/$set-confident --out $C/held-$set-confident
done
