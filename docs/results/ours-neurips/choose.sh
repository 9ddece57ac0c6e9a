#!/usr/bin/env bash
# issue #12, after ours.sh: ours+teacher's own choice of where its shield acts on ieee36-neurips, on
# the first 63 training episodes as ../shield-choice/neurips.sh chose for safety-sac+teacher: from
# keep's forecast overload (act_rho the runs' 0.85, shield_act_rho 1.0) or from 0.95 (the grid's
# danger threshold, what ours.sh carried over), the loading choice, 8 of K from the DC screen, the
# expert's reserve.  The references on those episodes are ../shield-choice/'s.  Then the setting
# ours.sh did not run, held out (an ablation, or the choice if the training episodes pick it).
set -euo pipefail
M=.venv/bin/magrid
C=experiments/shield-choice
X=experiments/ours-neurips
runs=$(ls -d $X/pure/runs/ours+teacher/seed-* | paste -sd,)
out=$X/train63
mkdir -p $out && cp -rn $C/neurips-train63/do-nothing $C/neurips-train63/greedy $out/
settings=("1.0 --set shield_act_rho=1.0" "0.95 --set act_rho=0.95 --set shield_act_rho=0.95")
for setting in "${settings[@]}"; do
  set -- $setting; name=$1; shift
  [ -f $out/shield16-$name/results.json ] || time $M evaluate --env ieee36-neurips --agent $runs \
    --episodes 63 --checkpoint last --shield 16 "$@" --set shield_screen=8 --set shield_unsafe=128 \
    --set shield_choice=loading --workers 2 --set split=train --out $out/shield16-$name
done
held=$X/held-1.0-screen8
mkdir -p $held/eval && ln -sfn ../pure/runs $held/runs
cp -rn $C/neurips/eval/do-nothing $C/neurips/eval/greedy $held/eval/
time $M compare --env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --methods ours+teacher \
  --references do-nothing,greedy --workers 2 --shields 16 --shield-screen 8 --shield-unsafe 128 \
  --shield-act-rho 1.0 --out $held
