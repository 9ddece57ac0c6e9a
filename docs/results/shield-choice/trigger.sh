#!/usr/bin/env bash
# issue #12: the one pair of shield triggers not compared on ieee36's training episodes: acting from
# 0.95 (the grid's danger threshold, chosen over 0.85 by choose.sh / ours.sh) against 1.0 (keep's
# forecast overload, the default until shield_act_rho became the grid's danger threshold).  The runs
# and settings ../shield-cost/ chose (safety-sac+teacher: the safety choice, `metric`; ours+teacher:
# the loading choice, `paper-then-metric`), shield_act_rho the one change, on the same 45 augmented
# training episodes; the 0.95 side is ../shield-cost/'s evaluations.  Run from the repository root.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
D=experiments/dagger-ieee36
C=experiments/shield-choice
X=experiments/shield-cost
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
for method in safety ours; do
  runs=$(ls -d $D/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,) choice=safety cost=metric
  [ $method = ours ] && runs=$(ls -d $C/ours-ieee36/runs/ours+teacher/seed-* | paste -sd,) \
    choice=loading cost=paper-then-metric
  out=$X/ieee36-aug45/$method-$cost-from-1.0
  [ -f $out/results.json ] || time $M evaluate --env ieee36 --agent $runs --episodes 45 --checkpoint last \
    --shield 16 --set act_rho=0.95 --set shield_act_rho=1.0 --set shield_screen=8 \
    --set shield_choice=$choice --set shield_cost=$cost --workers "${WORKERS:-2}" --set split=train $AUG \
    --out $out
done
