#!/usr/bin/env bash
# issue #12: on ieee36-neurips the shield's decision time is 1/5.8-1/7.7 of the exhaustive greedy's
# (../ours-neurips/bench.sh), most of it the expert's reserve (while the best of the K still overloads
# a line, the DC screen's next candidates up to shield_unsafe = 128 in all).  A smaller reserve, chosen
# on the first 63 training episodes: shield_unsafe 0 (none) and 32 beside ../shield-choice/'s 128, on
# the safety-sac+teacher runs of ../shield-choice/neurips.sh, shield16 from 0.95, 8 of K from the DC
# screen, the loading choice.  (64 was started and stopped for time; the training episodes keep 128,
# so nothing new was held out or benched.)  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
C=experiments/shield-choice
X=experiments/reserve-neurips
runs=$(ls -d $C/neurips/runs/safety-sac+teacher/seed-* | paste -sd,)
for reserve in 0 32; do
  out=$X/train63/shield16-unsafe$reserve
  [ -f $out/results.json ] || time $M evaluate --env ieee36-neurips --agent $runs --episodes 63 \
    --checkpoint last --shield 16 --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=8 \
    --set shield_unsafe=$reserve --set shield_choice=loading --workers 2 --set split=train --out $out
done
