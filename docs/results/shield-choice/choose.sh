#!/usr/bin/env bash
# issue #12: how the shield acts, chosen on training episodes: from which max loading it acts
# (act_rho = shield_act_rho: 0.85, the runs' danger threshold, as ../dagger-ieee36/shield.sh; or 0.95,
# ieee36's own, where the greedy expert acts) and which qualifying candidate runs (shield_choice:
# loading, the lowest simulated max loading, the default; safety, the lowest simulated safety cost
# among the candidates out of danger, then loading).  The D0+D1 runs of ../dagger-ieee36/ (run.sh:
# experiments/dagger-ieee36/aggregated), shield16 with 8 from the DC screen, on ../train-choice/'s 45
# augmented training episodes, the references beside them; then held out, every setting (the one the
# training episodes choose, the others as ablations; 0.85 with loading is
# ../dagger-ieee36/tables-aggregated-shield.md).
set -euo pipefail
M=.venv/bin/magrid
X=experiments/dagger-ieee36
out=experiments/shield-choice/ieee36-aug45
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
runs=$(ls -d $X/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
for agent in do-nothing greedy; do
  [ -f $out/$agent/results.json ] || time $M evaluate --env ieee36 --agent $agent --episodes 45 --workers 2 \
    --set split=train $AUG --out $out/$agent
done
for act in 0.85 0.95; do
  for choice in loading safety; do
    [ -f $out/shield16-$act-$choice/results.json ] || time $M evaluate --env ieee36 --agent $runs \
      --episodes 45 --checkpoint last --shield 16 --set act_rho=$act --set shield_act_rho=$act \
      --set shield_screen=8 --set shield_choice=$choice --workers 2 --set split=train $AUG \
      --out $out/shield16-$act-$choice
  done
done
# held out (runs linked, references copied, as ../dagger-ieee36/shield.sh)
for act in 0.85 0.95; do
  for choice in loading safety; do
    [ $act-$choice != 0.85-loading ] || continue  # ../dagger-ieee36/tables-aggregated-shield.md
    acting="--shield-act-rho $act --shield-screen 8 --shield-choice $choice"
    [ $act = 0.85 ] || acting="--act-rho $act $acting"  # 0.85: the runs' own danger threshold
    held=experiments/shield-choice/ieee36-held-$act-$choice
    mkdir -p $held/eval && ln -sfn ../../../$X/aggregated/runs $held/runs
    cp -r $X/aggregated/eval/do-nothing $X/aggregated/eval/greedy $held/eval/
    time $M compare --env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last \
      --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 \
      --methods safety-sac+teacher --teacher $X/teach-expert $X/teach-dagger1 --references do-nothing,greedy \
      --shields 16 $acting --workers 2 --out $held
  done
done
# decision time on the same 24 danger states of the evaluation episodes, in one process: the shield
# as ../dagger-ieee36/shield.sh ran it and as the training episodes choose, beside the fast and the
# exhaustive greedy (scripts/bench_step.py; the machine otherwise idle)
run=$X/aggregated/runs/safety-sac+teacher/seed-0
.venv/bin/python scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --shield 16 \
  --shield-act-rho 0.85 --shield-screen 8 --run $run --out experiments/shield-choice/bench-0.85-loading
.venv/bin/python scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --shield 16 --act-rho 0.95 \
  --shield-act-rho 0.95 --shield-screen 8 --shield-choice safety --run $run \
  --out experiments/shield-choice/bench-0.95-safety
