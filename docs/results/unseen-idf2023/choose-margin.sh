#!/usr/bin/env bash
# How much the pure policy's gate must prefer a proposal to keep (gate_margin, in the reward critic's
# Q), chosen on the unseen network's training time series only: 0 (the default, any proposal valued
# above keep), 1, 3, 10 (over every gap of taught seed 0's decisions on 2 of these episodes), 30 and
# 1000 (meant to refuse every proposal: the pure policy then only reconnects lines and reverts
# substations out of danger, and keeps in danger).  The
# reward gate from the danger threshold, for the runs of taught.sh and untaught.sh (3 seeds each);
# 6 episodes of the one training time series, against do-nothing and greedy measured there by
# choose-pure.sh, and the reconnect agent (what the pure policy does when its gate refuses all).
# Then the chosen margins held out.  Run from the repository root after taught.sh, untaught.sh and
# choose-pure.sh; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
OUT=$E/choose-margin
for margin in 0 1 3 10 30 1000; do
  for method in safety-sac+teacher:compare-idf-taught safety-sac:compare-idf-untaught; do
    label=${method%%:*}; folder=${method##*:}
    runs=$(ls -d $E/$folder/runs/$label/seed-* | paste -sd,)
    [ -f "$OUT/$label-margin$margin/results.json" ] && continue
    $M evaluate --env "$IDF" --agent "$runs" --episodes 6 --seed 0 --checkpoint last --shield 0 --workers 2 \
      --set split=train --set gate_margin=$margin --out "$OUT/$label-margin$margin"
  done
done
[ -f "$E/choose-pure/reconnect/results.json" ] || $M evaluate --env "$IDF" --agent reconnect --episodes 6 \
  --seed 0 --workers 2 --set split=train --out $E/choose-pure/reconnect
# held out: the reconnect agent, and each method with the margin its training series chose (longest
# survival, then SafetyCost: summarise_choice.py): 10 taught, 1000 untaught
[ -f "$E/heldout-reconnect/results.json" ] || $M evaluate --env "$IDF" --agent reconnect --episodes 3 --seed 0 \
  --workers 2 --out $E/heldout-reconnect
for chosen in safety-sac+teacher:compare-idf-taught:10 safety-sac:compare-idf-untaught:1000; do
  IFS=: read -r label folder margin <<< "$chosen"
  runs=$(ls -d $E/$folder/runs/$label/seed-* | paste -sd,)
  [ -f "$E/heldout-margin/$label/results.json" ] && continue
  $M evaluate --env "$IDF" --agent "$runs" --episodes 3 --seed 0 --checkpoint last --shield 0 --workers 2 \
    --set gate_margin=$margin --out "$E/heldout-margin/$label"
done
