#!/usr/bin/env bash
# Leaving lines out *and* a gate margin, chosen together on the unseen network's training time series
# only: without reconnections (choose-reconnect.sh) the pure policies' own changes still harm
# (training 180.0 taught, 130.4 untaught against doing nothing's 365.7); a margin high enough to refuse
# every proposal makes the policy do nothing, so on this grid the margin decides how many of the
# learned changes are worth their risk.  Pure (K = 0, the reward gate from the danger threshold),
# safe_reconnect=false, gate_margin 1, 3, 10, 30, 1000 (0 is choose-reconnect.sh's), for the runs of
# taught.sh and untaught.sh (3 seeds each); 6 episodes of the training time series.  Then each
# method's choice (longest survival, then SafetyCost: summarise_choice.py) held out.
# Run from the repository root after choose-reconnect.sh; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
E=experiments/unseen
IDF="$(.venv/bin/python -c 'import grid2op, pathlib; print(pathlib.Path(grid2op.__file__).parent / "data" / "l2rpn_idf_2023")')"
OUT=$E/choose-both
for margin in 1 3 10 30 1000; do
  for method in safety-sac+teacher:compare-idf-taught safety-sac:compare-idf-untaught; do
    label=${method%%:*}; folder=${method##*:}
    runs=$(ls -d $E/$folder/runs/$label/seed-* | paste -sd,)
    [ -f "$OUT/$label-noreconnect-margin$margin/results.json" ] && continue
    $M evaluate --env "$IDF" --agent "$runs" --episodes 6 --seed 0 --checkpoint last --shield 0 --workers 2 \
      --set split=train --set safe_reconnect=false --set gate_margin=$margin \
      --out "$OUT/$label-noreconnect-margin$margin"
  done
done
# held out: margins 30 and 1000 tie on the training series (both refuse every proposal there: the
# policy does nothing), so both are held out, each method
for margin in 30 1000; do
  for method in safety-sac+teacher:compare-idf-taught safety-sac:compare-idf-untaught; do
    label=${method%%:*}; folder=${method##*:}
    runs=$(ls -d $E/$folder/runs/$label/seed-* | paste -sd,)
    [ -f "$E/heldout-both/$label-margin$margin/results.json" ] && continue
    $M evaluate --env "$IDF" --agent "$runs" --episodes 3 --seed 0 --checkpoint last --shield 0 --workers 2 \
      --set safe_reconnect=false --set gate_margin=$margin --out "$E/heldout-both/$label-margin$margin"
  done
done
