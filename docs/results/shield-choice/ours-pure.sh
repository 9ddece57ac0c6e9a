#!/usr/bin/env bash
# issue #12: pure.sh's choice for ours+teacher (ours.sh's runs): the pure policy (K = 0) acting from
# 0.85 (the runs' danger threshold: ours.sh's held-out 816.7) or 0.95, with the reward gate (the
# default) or the actors, chosen on the same 45 augmented training episodes by pure.sh's rule (the
# longest mean survival, then the lower SafetyCost); then held out every setting.  Run from the
# repository root after ours.sh; MAGRID overrides the command (a snapshot, for instance).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
D=experiments/dagger-ieee36
X=experiments/shield-choice
out=$X/ours-ieee36-aug45
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
runs=$(ls -d $X/ours-ieee36/runs/ours+teacher/seed-* | paste -sd,)
for act in 0.85 0.95; do
  for gate in reward actor; do
    [ -f $out/pure-$act-$gate/results.json ] || time $M evaluate --env ieee36 --agent $runs --episodes 45 \
      --checkpoint last --shield 0 --set act_rho=$act --set gate=$gate --workers 2 --set split=train $AUG \
      --out $out/pure-$act-$gate
  done
done
common="--env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 --methods ours+teacher \
  --teacher $D/teach-expert $D/teach-dagger1 --references do-nothing,greedy --workers 2"
for act in 0.85 0.95; do
  for gate in reward actor; do
    [ $act-$gate != 0.85-reward ] || continue  # ours.sh's $X/ours-ieee36
    held=$X/ours-ieee36-held-pure-$act-$gate
    [ -f $held/results.json ] && continue
    acting="--gate $gate"; [ $act = 0.85 ] || acting="--act-rho $act $acting"
    mkdir -p $held/eval && ln -sfn ../ours-ieee36/runs $held/runs
    cp -r $X/ours-ieee36/eval/do-nothing $X/ours-ieee36/eval/greedy $held/eval/
    time $M compare $common --shields 0 $acting --out $held
  done
done
