#!/usr/bin/env bash
# The analysis of gain.py carried one step on: screen.sh's 8 candidates on the 45 screened training
# episodes where the greedy expert outlives doing nothing by the most (gain-indices.txt, written by
# gain.py), each a plain evaluation as `magrid choose` plays it; gain.py then ranks them by choose's
# rule.  Devised after held-all.sh's held-out numbers: an analysis, not a choice.  Run after gain.py.
# CANDIDATES (say "0 2") plays only those of the 8 (each took 4 min 30 s here beside a CI run).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
C=experiments/choose-neurips
runs=$(ls -d $C/ours/runs/ours+teacher/seed-* | paste -sd,)
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
.venv/bin/python docs/results/choose-ieee36/candidate_flags.py "$C/screened/choice.yaml" \
  > /tmp/choose-neurips-candidates.txt
indices="[$(cat $C/gain-indices.txt)]"
while IFS=$'\t' read -r i flags; do
  [[ " ${CANDIDATES:-$i} " == *" $i "* ]] || continue
  [ -f $C/gain-candidates/$i/results.json ] || $M evaluate --env ieee36-neurips --agent "$runs" --episodes 360 \
    --set split=train --set "episode_indices=$indices" $AUG --workers 2 $flags --out $C/gain-candidates/$i > /dev/null
done < /tmp/choose-neurips-candidates.txt
