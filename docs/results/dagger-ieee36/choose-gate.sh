#!/usr/bin/env bash
# issue #12: what ranks the shield's candidates for the D0+D1 runs (run.sh: experiments/dagger-ieee36/
# aggregated), chosen on training episodes only: the reward critic (the default) against Safety-SAC's
# Lagrangian Q - lambda Qc (the safety critic ranking too), shield16 as shield.sh, on
# ../train-choice/'s 45 augmented training episodes; then the held-out evaluation of the other gate
# as an ablation (the chosen one is in shield.sh's tables when it is the reward).
set -euo pipefail
M=.venv/bin/magrid
X=experiments/dagger-ieee36
out=$X/gate-choice-aug45
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
SHIELD="--shield 16 --set shield_act_rho=0.85 --set shield_screen=8"
for agent in do-nothing greedy; do
  $M evaluate --env ieee36 --agent $agent --episodes 45 --workers 2 --set split=train $AUG --out $out/$agent
done
runs=$(ls -d $X/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
for gate in reward lagrangian; do
  $M evaluate --env ieee36 --agent $runs --episodes 45 --checkpoint last $SHIELD --workers 2 \
    --set split=train --set gate=$gate $AUG --out $out/shield16-$gate
done
# held out, the Lagrangian gate (runs linked, references copied, as shield.sh)
held=$X/aggregated-shield-lagrangian
mkdir -p $held/eval && ln -sfn ../aggregated/runs $held/runs
cp -r $X/aggregated/eval/do-nothing $X/aggregated/eval/greedy $held/eval/
$M compare --env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 --methods safety-sac+teacher \
  --teacher $X/teach-expert $X/teach-dagger1 --references do-nothing,greedy --shields 16 \
  --shield-act-rho 0.85 --shield-screen 8 --gate lagrangian --workers 2 --out $held
