#!/usr/bin/env bash
# How the shield acts on the unseen network, chosen on its training time series only (never the
# held-out one), as docs/results/shield-choice/ chose it on the named grids: survival first, then
# SafetyCost.  K = 16 (8 from the DC screen, the default), for the runs of taught.sh and untaught.sh
# (3 seeds each), with each acting option that could lower the SafetyCost changed alone:
#   the default (paper's safety cost, the lowest loading, no reserve);
#   shield_cost=metric / paper-then-metric (admit a candidate that ends an overload by moving a bus
#   out of band, as the greedy expert does);  shield_unsafe=128 (the expert's reserve in hard states);
#   shield_choice=safety (first out of danger, by the safety cost).
# 6 episodes of the one training time series (seeds 100000-100005), against do-nothing and greedy
# measured there by choose-pure.sh.  Run from the repository root after taught.sh, untaught.sh and
# choose-pure.sh; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
OUT=$E/choose-shield
for setting in - shield_cost=metric shield_cost=paper-then-metric shield_unsafe=128 shield_choice=safety; do
  for method in safety-sac+teacher:compare-idf-taught safety-sac:compare-idf-untaught; do
    label=${method%%:*}; folder=${method##*:}
    runs=$(ls -d $E/$folder/runs/$label/seed-* | paste -sd,)
    extra=(); [ "$setting" != - ] && extra=(--set "$setting")
    [ -f "$OUT/$label-$setting/results.json" ] && continue
    $M evaluate --env "$IDF" --agent "$runs" --episodes 6 --seed 0 --checkpoint last --shield 16 --workers 2 \
      --set split=train "${extra[@]}" --out "$OUT/$label-$setting"
  done
done
# the setting the training series chose for both methods (shield_cost=paper-then-metric), held out
for method in safety-sac+teacher:compare-idf-taught safety-sac:compare-idf-untaught; do
  label=${method%%:*}; folder=${method##*:}
  runs=$(ls -d $E/$folder/runs/$label/seed-* | paste -sd,)
  [ -f "$E/heldout-shield/$label/results.json" ] && continue
  $M evaluate --env "$IDF" --agent "$runs" --episodes 3 --seed 0 --checkpoint last --shield 16 --workers 2 \
    --set shield_cost=paper-then-metric --out "$E/heldout-shield/$label"
done
