#!/usr/bin/env bash
# issue #12: the learned loading forecast (sac.forecast, the +forecast variant) and acting on it
# (act_forecast), beside the same method without it.  Run from the repository root.  The compares
# after the first of each grid reuse its runs (runs/ linked, references copied) and only evaluate.
set -euo pipefail
M=.venv/bin/magrid
$M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 --workers 2 --out experiments/teach-ieee36-300
$M teach --env ieee36 --episodes 20 --seed 2000 --danger-rho 0.85 --out experiments/teach-ieee36-s2000
$M teach --env ieee36-neurips --episodes 40 --danger-rho 0.85 --workers 2 --out experiments/teach-ieee36-neurips

both=safety-sac+teacher,safety-sac+teacher+forecast
ieee36="--env ieee36 --teacher experiments/teach-ieee36-300 --seeds 3 --steps 10000 --danger-rho 0.85 \
  --shields 0 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0"
neurips="--env ieee36-neurips --teacher experiments/teach-ieee36-neurips --seeds 3 --steps 10000 \
  --danger-rho 0.85 --shields 0 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
  --set refine.every=40"
reuse() {  # an evaluation-only folder on the runs of experiments/$1
  mkdir -p experiments/$2/eval && ln -sfn ../$1/runs experiments/$2/runs
  cp -r experiments/$1/eval/do-nothing experiments/$1/eval/greedy experiments/$2/eval/
}
# trains both; the reward gate, the forecasting runs acting on the forecast
$M compare $ieee36 --methods $both --gate reward --act-forecast 1.0 --workers 2 --out experiments/fc-ieee36
reuse fc-ieee36 fc-ieee36-actor
$M compare $ieee36 --methods $both --gate actor --act-forecast 1.0 --workers 1 --out experiments/fc-ieee36-actor
reuse fc-ieee36 fc-ieee36-actor-notrigger
$M compare $ieee36 --methods safety-sac+teacher+forecast --gate actor --workers 1 --out experiments/fc-ieee36-actor-notrigger
reuse fc-ieee36 fc-ieee36-actor-act1
$M compare $ieee36 --methods $both --gate actor --act-rho 1.0 --workers 1 --out experiments/fc-ieee36-actor-act1
$M compare $neurips --methods $both --gate reward --act-forecast 1.0 --workers 2 --out experiments/fc-ieee36-neurips
reuse fc-ieee36-neurips fc-ieee36-neurips-actor
$M compare $neurips --methods $both --gate actor --act-forecast 1.0 --workers 2 --out experiments/fc-ieee36-neurips-actor

# the gate on the training windows (the forecasting runs acting on the forecast; on ieee36 only those)
for spec in "ieee36 fc-ieee36 safety-sac+teacher+forecast" \
  "ieee36-neurips fc-ieee36-neurips safety-sac+teacher+forecast safety-sac+teacher"; do
  set -- $spec
  for method in "${@:3}"; do
    runs=$(ls -d experiments/$2/runs/$method/seed-* | paste -sd,)
    trigger=""; [ $method = safety-sac+teacher+forecast ] && trigger="--set act_forecast=1.0"
    for gate in reward actor; do
      $M evaluate --env $1 --agent $runs --episodes 9 --checkpoint last --shield 0 --set split=train \
        --set gate=$gate $trigger --out experiments/fc-choice/$1-$method-$gate
    done
  done
done
for s in 0 1 2; do
  python scripts/forecast_quality.py --run experiments/fc-ieee36/runs/safety-sac+teacher+forecast/seed-$s \
    --teacher experiments/teach-ieee36-s2000 --out experiments/fq-ieee36-seed$s
done
python scripts/encoder_reuse.py --run experiments/fc-ieee36/runs/safety-sac+teacher+forecast/seed-0 \
  --out experiments/encoder-reuse/fc-seed0
reuse fc-ieee36-neurips fc-ieee36-neurips-actor-act1
$M compare $neurips --methods $both --gate actor --act-rho 1.0 --workers 2 --out experiments/fc-ieee36-neurips-actor-act1
