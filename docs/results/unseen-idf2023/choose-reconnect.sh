#!/usr/bin/env bash
# Whether the trained runs should reconnect lines out of danger (safe_reconnect), chosen on the unseen
# network's training time series only: on it the reconnect agent survives 221.8 of 575 against doing
# nothing's 365.7 (choose-margin.sh), and every pure policy dies where the reconnect agent does.
# Pure (K = 0, the reward gate from the danger threshold) and shielded (K = 16 with the shield_cost the
# training series chose, choose-shield.sh), each with and without reconnections out of danger, for
# the runs of taught.sh and untaught.sh (3 seeds each); 6 episodes of the training time series.
# Then the chosen settings held out.  Run from the repository root after choose-shield.sh and
# choose-margin.sh; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
OUT=$E/choose-reconnect
for shield in "0 -" "16 shield_cost=paper-then-metric"; do
  set -- $shield; k=$1; extra=(); [ "$2" != - ] && extra=(--set "$2")
  for method in safety-sac+teacher:compare-idf-taught safety-sac:compare-idf-untaught; do
    label=${method%%:*}; folder=${method##*:}
    runs=$(ls -d $E/$folder/runs/$label/seed-* | paste -sd,)
    [ -f "$OUT/$label-shield$k-noreconnect/results.json" ] && continue
    $M evaluate --env "$IDF" --agent "$runs" --episodes 6 --seed 0 --checkpoint last --shield $k --workers 2 \
      --set split=train --set safe_reconnect=false "${extra[@]}" --out "$OUT/$label-shield$k-noreconnect"
  done
done
# the choices that leave lines out (summarise_choice.py per method and K), held out: the untaught
# runs pure, the taught runs shielded; the others keep reconnecting (already held out)
runs=$(ls -d $E/compare-idf-untaught/runs/safety-sac/seed-* | paste -sd,)
[ -f "$E/heldout-noreconnect/safety-sac-shield0/results.json" ] || $M evaluate --env "$IDF" --agent "$runs" \
  --episodes 3 --seed 0 --checkpoint last --shield 0 --workers 2 --set safe_reconnect=false \
  --out "$E/heldout-noreconnect/safety-sac-shield0"
runs=$(ls -d $E/compare-idf-taught/runs/safety-sac+teacher/seed-* | paste -sd,)
[ -f "$E/heldout-noreconnect/safety-sac+teacher-shield16/results.json" ] || $M evaluate --env "$IDF" \
  --agent "$runs" --episodes 3 --seed 0 --checkpoint last --shield 16 --workers 2 --set safe_reconnect=false \
  --set shield_cost=paper-then-metric --out "$E/heldout-noreconnect/safety-sac+teacher-shield16"
