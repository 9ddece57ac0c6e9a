#!/bin/bash
# the imitate_rho=1.0 runs: the pure policy's gate chosen on training windows (split=train), as gate-choice.sh
cd /work/main
for spec in "ieee36 cons-ieee36" "ieee118 cons-ieee118" "ieee36-neurips cons-ieee36-neurips"; do
  set -- $spec; grid=$1; folder=$2
  runs=$(ls -d experiments/$folder/runs/safety-sac+teacher/seed-* | paste -sd,)
  for gate in reward actor; do
    .venv/bin/magrid evaluate --env $grid --agent $runs --episodes 9 --checkpoint last --shield 0 \
      --set split=train --set gate=$gate --out experiments/cons-choice/$grid-pure-$gate > experiments/cons-choice/$grid-pure-$gate.log 2>&1
  done
done
