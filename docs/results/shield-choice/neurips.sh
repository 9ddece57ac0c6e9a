#!/usr/bin/env bash
# issue #12: choose.sh's question on ieee36-neurips, where the shield survives a few steps less than
# greedy (../shield-speed/: 775.4 against 780.3).  Teacher data and runs as ../forecast/fc.sh makes
# them (40 expert episodes; safety-sac+teacher, 3 seeds x 10,000 grid steps), then how the shield acts,
# chosen on the first 63 training episodes (as ../train-choice/): from keep's forecast overload
# (act_rho the runs' 0.85, shield_act_rho 1.0: ../shield-speed/'s choice) or from 0.95 (the grid's
# danger threshold, where greedy acts), each with the loading choice (the safety choice tied on ieee36,
# choose.sh, and a shielded evaluation of the 189 training episodes takes 10-27 min here: left out);
# shield16, 8 from the DC screen, the expert's reserve (shield_unsafe 128, ../shield-speed/'s choice).
# Held out: both settings (the chosen one, the other as an ablation).  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
X=experiments/shield-choice
teacher=$X/teach-neurips
[ -f $teacher/card.yaml ] || $M teach --env ieee36-neurips --episodes 40 --danger-rho 0.85 --workers 2 --out $teacher
common="--env ieee36-neurips --teacher $teacher --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last \
  --set eval.every=0 --set teacher.imitate_rho=1.0 --methods safety-sac+teacher --references do-nothing,greedy \
  --workers 2"
time $M compare $common --shields 0 --out $X/neurips      # trains; the pure policy held out
out=$X/neurips-train63
for agent in do-nothing greedy; do
  [ -f $out/$agent/results.json ] || $M evaluate --env ieee36-neurips --agent $agent --episodes 63 \
    --workers 2 --set split=train --out $out/$agent
done
runs=$(ls -d $X/neurips/runs/safety-sac+teacher/seed-* | paste -sd,)
settings=("1.0 --set shield_act_rho=1.0" "0.95 --set act_rho=0.95 --set shield_act_rho=0.95")
for setting in "${settings[@]}"; do
  set -- $setting; name=$1; shift
  for choice in loading; do
    [ -f $out/shield16-$name-$choice/results.json ] || time $M evaluate --env ieee36-neurips --agent $runs \
      --episodes 63 --checkpoint last --shield 16 "$@" --set shield_screen=8 --set shield_unsafe=128 \
      --set shield_choice=$choice --workers 2 --set split=train --out $out/shield16-$name-$choice
  done
done
held() {  # held NAME [compare acting flags]: runs linked, references copied
  name=$1; shift
  mkdir -p $X/$name/eval && ln -sfn ../neurips/runs $X/$name/runs
  cp -r $X/neurips/eval/do-nothing $X/neurips/eval/greedy $X/$name/eval/
  time $M compare $common --shields 16 --shield-screen 8 --shield-unsafe 128 "$@" --out $X/$name
}
held neurips-held-1.0-loading --shield-act-rho 1.0
held neurips-held-0.95-loading --act-rho 0.95 --shield-act-rho 0.95
