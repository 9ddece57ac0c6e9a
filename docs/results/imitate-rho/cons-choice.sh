#!/bin/bash
# issue #12, chosen on training windows (split=train): the shield's trigger (keep's forecast at 0.85 or
# 0.99 / 1.0), on the imitate_rho=1.0 runs (last.pt, the actors rank)
cd /work/main
grid=$1; folder=$2; acts=$3; mkdir -p experiments/cons-choice
runs=$(ls -d experiments/$folder/runs/safety-sac+teacher/seed-* | paste -sd,)
for act in $acts; do
  .venv/bin/magrid evaluate --env $grid --agent $runs --episodes 9 --checkpoint last --shield 16 --workers 1 \
    --set split=train --set gate=actor --set shield_act_rho=$act --set shield_screen=8 --set shield_unsafe=128 \
    --out experiments/cons-choice/$grid-shield-$act > experiments/cons-choice/$grid-shield-$act.log 2>&1
done
