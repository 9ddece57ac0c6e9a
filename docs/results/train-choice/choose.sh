#!/usr/bin/env bash
# issue #12: how the pure policy acts, chosen on training episodes only, for the runs of
# ../forecast/ (fc.sh: experiments/fc-ieee36, experiments/fc-ieee36-neurips) and ours+teacher+forecast
# on ieee36 (trained here).  Run from the repository root.  What ran: experiments/hard-choice/*.sh.
set -euo pipefail
M=.venv/bin/magrid
ieee36="--env ieee36 --teacher experiments/teach-ieee36-300 --seeds 3 --steps 10000 --danger-rho 0.85 \
  --shields 0 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0"
# ours+teacher+forecast: trained, held out with the reward gate (8 min 40 s a seed, the machine shared)
$M compare $ieee36 --methods ours+teacher+forecast --gate reward --act-forecast 1.0 --workers 1 --out experiments/fc-ieee36-ours
# ... and with the actors (evaluation only: runs/ linked, do-nothing and greedy copied)
mkdir -p experiments/fc-ieee36-ours-actor/eval && ln -sfn ../fc-ieee36-ours/runs experiments/fc-ieee36-ours-actor/runs
cp -r experiments/fc-ieee36-ours/eval/do-nothing experiments/fc-ieee36-ours/eval/greedy experiments/fc-ieee36-ours-actor/eval/
$M compare $ieee36 --methods ours+teacher+forecast --gate actor --act-forecast 1.0 --workers 2 --out experiments/fc-ieee36-ours-actor

# the settings: the reward gate (the default; the forecasting runs acting on the forecast), and the
# actors acting at the line limit (act_forecast 1.0 with the forecast, act_rho 1.0 without)
settings=("fc-ieee36 safety-sac+teacher+forecast reward act_forecast=1.0"
          "fc-ieee36 safety-sac+teacher+forecast actor act_forecast=1.0"
          "fc-ieee36 safety-sac+teacher reward -"
          "fc-ieee36 safety-sac+teacher actor act_rho=1.0"
          "fc-ieee36-ours ours+teacher+forecast reward act_forecast=1.0"
          "fc-ieee36-ours ours+teacher+forecast actor act_forecast=1.0")
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
choose() {  # choose GRID OUT EPISODES [extra evaluate flags]: every setting and the references
  grid=$1; out=$2; n=$3; shift 3
  for agent in do-nothing greedy; do
    $M evaluate --env $grid --agent $agent --episodes $n --workers 2 --set split=train "$@" --out $out/$agent
  done
  for spec in "${settings[@]}"; do
    set -- $spec "$@"; folder=$1; method=$2; gate=$3; trigger=$4; shift 4
    [ $grid = ieee36-neurips ] && { [ $method = ours+teacher+forecast ] && continue; folder=fc-ieee36-neurips; }
    runs=$(ls -d experiments/$folder/runs/$method/seed-* | paste -sd,)
    extra=(); [ $trigger != - ] && extra=(--set $trigger)
    $M evaluate --env $grid --agent $runs --episodes $n --checkpoint last --shield 0 --workers 2 \
      --set split=train --set gate=$gate "${extra[@]}" "$@" --out $out/$method-$gate-$trigger
  done
}
choose ieee36 experiments/hard-choice/ieee36-all63 63            # the first 63 training episodes as they are
choose ieee36-neurips experiments/hard-choice/ieee36-neurips-all63 63
choose ieee36 experiments/hard-choice/ieee36-aug45 45 $AUG       # 45 of them, augmented
.venv/bin/python docs/results/train-choice/summarise.py ieee36-all63 ieee36-neurips-all63 ieee36-aug45
