#!/usr/bin/env bash
# issue #12, after ours.sh: how ours+teacher's pure policy acts on ieee36-neurips, chosen on the
# first 63 training episodes (the set ../train-choice/ and ../shield-choice/ chose on there): the
# reward gate from the runs' own danger threshold 0.85 (ours.sh's held-out figure), the reward gate
# from 0.95 (the grid's danger threshold, as ../shield-choice/pure.sh chose on ieee36), or the actors
# at the line limit (act_rho 1.0, gate actor, as ../train-choice/ offered).  The references on those
# episodes are ../shield-choice/'s.  Then every setting held out (the chosen one and the others as
# ablations; 0.85 with the reward gate is ours.sh's pure compare).  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
C=experiments/shield-choice
X=experiments/ours-neurips
runs=$(ls -d $X/pure/runs/ours+teacher/seed-* | paste -sd,)
out=$X/train63-pure
mkdir -p $out && cp -rn $C/neurips-train63/do-nothing $C/neurips-train63/greedy $out/
settings=("0.85-reward" "0.95-reward --set act_rho=0.95" "1.0-actor --set act_rho=1.0 --set gate=actor")
for setting in "${settings[@]}"; do
  set -- $setting; name=$1; shift
  [ -f $out/$name/results.json ] || time $M evaluate --env ieee36-neurips --agent $runs --episodes 63 \
    --checkpoint last --shield 0 "$@" --workers 2 --set split=train --out $out/$name
done
common="--env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --methods ours+teacher \
  --references do-nothing,greedy --workers 2 --shields 0"
for setting in "0.95-reward --act-rho 0.95" "1.0-actor --act-rho 1.0 --gate actor"; do
  set -- $setting; name=$1; shift
  held=$X/held-pure-$name
  [ -f $held/results.json ] && continue
  mkdir -p $held/eval && ln -sfn ../pure/runs $held/runs
  cp -rn $C/neurips/eval/do-nothing $C/neurips/eval/greedy $held/eval/
  time $M compare $common "$@" --out $held
done
