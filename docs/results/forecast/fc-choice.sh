#!/bin/bash
# the forecasting runs: the pure policy's gate (acting on the forecast, act_forecast 1.0) chosen on training windows
set -euo pipefail  # from the repository root
grid=$1; folder=$2
runs=$(ls -d experiments/$folder/runs/safety-sac+teacher+forecast/seed-* | paste -sd,)
for gate in reward actor; do
  .venv/bin/magrid evaluate --env $grid --agent $runs --episodes 9 --checkpoint last --shield 0 \
    --set split=train --set gate=$gate --set act_forecast=1.0 --out experiments/fc-choice/$grid-$gate
done
