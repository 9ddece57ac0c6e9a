#!/usr/bin/env bash
# issue #12: the pure policy (K = 0) of the D0+D1 runs acting from 0.95 (where the shield now acts on
# ieee36, choose.sh) against 0.85 (their danger threshold, ../dagger-ieee36/'s held-out 823.1), with
# the reward gate (the default) and the actors, chosen on the 45 augmented training episodes; then
# held out every setting.  Run from the repository root after choose.sh.
set -euo pipefail
M=.venv/bin/magrid
D=experiments/dagger-ieee36
X=experiments/shield-choice
out=$X/ieee36-aug45
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
runs=$(ls -d $D/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
for act in 0.85 0.95; do
  for gate in reward actor; do
    [ -f $out/pure-$act-$gate/results.json ] || time $M evaluate --env ieee36 --agent $runs --episodes 45 \
      --checkpoint last --shield 0 --set act_rho=$act --set gate=$gate --workers 2 --set split=train $AUG \
      --out $out/pure-$act-$gate
  done
done
for act in 0.85 0.95; do
  for gate in reward actor; do
    [ $act-$gate != 0.85-reward ] || continue  # ../dagger-ieee36/tables-aggregated.md
    held=$X/ieee36-held-pure-$act-$gate
    acting="--gate $gate"; [ $act = 0.85 ] || acting="--act-rho $act $acting"
    mkdir -p $held/eval && ln -sfn ../../../$D/aggregated/runs $held/runs
    cp -r $D/aggregated/eval/do-nothing $D/aggregated/eval/greedy $held/eval/
    time $M compare --env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
      --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 --methods safety-sac+teacher \
      --teacher $D/teach-expert $D/teach-dagger1 --references do-nothing,greedy --shields 0 $acting \
      --workers 2 --out $held
  done
done
