#!/usr/bin/env bash
# How the pure policy acts on the unseen network, chosen on its training time series only (never the
# held-out one): the reward gate from the danger threshold (the default), the reward gate or the
# actors only from max rho 1.0 (a line at its limit), for the runs of taught.sh and untaught.sh.
# 6 training episodes (the one training time series, seeds 0-5), against do-nothing and greedy there.
# Run from the repository root after taught.sh and untaught.sh; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
OUT=$E/choose-pure
for agent in do-nothing greedy; do
  $M evaluate --env "$IDF" --agent $agent --episodes 6 --seed 0 --workers 2 --set split=train --out $OUT/$agent
done
for method in safety-sac+teacher:compare-idf-taught safety-sac:compare-idf-untaught; do
  label=${method%%:*}; folder=${method##*:}
  runs=$(ls -d $E/$folder/runs/$label/seed-* | paste -sd,)
  for setting in "reward -" "reward act_rho=1.0" "actor act_rho=1.0"; do
    set -- $setting; gate=$1; trigger=$2
    extra=(); [ "$trigger" != - ] && extra=(--set "$trigger")
    $M evaluate --env "$IDF" --agent "$runs" --episodes 6 --seed 0 --checkpoint last --shield 0 --workers 2 \
      --set split=train --set gate=$gate "${extra[@]}" --out $OUT/$label-$gate-$trigger
  done
done
# the setting the training episodes chose for the untaught runs (the reward gate from max rho 1.0; the
# taught runs' choice is the default, already held out in taught.sh), on the held-out episodes
runs=$(ls -d $E/compare-idf-untaught/runs/safety-sac/seed-* | paste -sd,)
$M evaluate --env "$IDF" --agent "$runs" --episodes 3 --seed 0 --checkpoint last --shield 0 --workers 2 \
  --set gate=reward --set act_rho=1.0 --out $E/heldout-untaught-reward-act_rho=1.0
