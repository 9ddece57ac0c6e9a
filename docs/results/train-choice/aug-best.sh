#!/bin/bash
# issue #12: best.pt chosen on augmented validation windows for the policy as it acts held out
# (the actors acting on the forecast), then held out with best.pt.
set -euo pipefail  # run from the repository root
.venv/bin/magrid compare --env ieee36 --teacher experiments/teach-ieee36-300 --seeds 3 --steps 10000 --danger-rho 0.85 \
  --shields 0 --checkpoint best --set teacher.imitate_rho=1.0 \
  --set eval.every=1000 --set eval.episodes=9 --set eval.augment.enabled=true --set eval.augment.scale_jitter=0.1 \
  --set eval.augment.noise=0.02 --set eval.augment.offset_jitter=72 --set eval.act_forecast=1.0 \
  --methods safety-sac+teacher+forecast,ours+teacher+forecast --gate actor --act-forecast 1.0 --workers 2 --out experiments/aug-best-ieee36
# (ours+teacher+forecast was stopped for time after the three safety-sac runs finished)
runs=$(ls -d experiments/aug-best-ieee36/runs/safety-sac+teacher+forecast/seed-* | paste -sd,)
.venv/bin/magrid evaluate --env ieee36 --agent $runs --episodes 9 --checkpoint best --shield 0 --workers 2 \
  --set gate=actor --set act_forecast=1.0 --out experiments/aug-best-ieee36/heldout-best        # 2 min 48 s
.venv/bin/magrid evaluate --env ieee36 --agent $runs --episodes 45 --checkpoint best --shield 0 --workers 2 \
  --set split=train --set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 \
  --set augment.offset_jitter=72 --set gate=actor --set act_forecast=1.0 \
  --out "experiments/hard-choice/ieee36-aug45/safety-sac+teacher+forecast-actor-act_forecast=1.0-best.pt"  # 8 min 27 s
