#!/usr/bin/env bash
# issue #12: choose.sh for the paper's method with the teacher (ours+teacher: Safety-SAC and the LLM
# refiner, the embedded SmolLM2), trained on the same D0+D1 data as ../dagger-ieee36/'s aggregated
# runs (3 seeds x 10,000 grid steps); the pure policy held out, then from where its shield acts (0.85
# or 0.95, the loading choice: the safety choice tied on the safety-sac+teacher runs and was left out
# for time) chosen on the 45 augmented training episodes, then held out both.  Run from the
# repository root, after choose.sh (its references on the training episodes are copied).
set -euo pipefail
M=.venv/bin/magrid
D=experiments/dagger-ieee36
X=experiments/shield-choice
common="--env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 --methods ours+teacher \
  --teacher $D/teach-expert $D/teach-dagger1 --references do-nothing,greedy --workers 2"
time $M compare $common --shields 0 --out $X/ours-ieee36   # trains; the pure policy held out
out=$X/ours-ieee36-aug45
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
runs=$(ls -d $X/ours-ieee36/runs/ours+teacher/seed-* | paste -sd,)
mkdir -p $out && cp -r $X/ieee36-aug45/do-nothing $X/ieee36-aug45/greedy $out/   # the same 45 episodes
for act in 0.85 0.95; do
  for choice in loading; do
    [ -f $out/shield16-$act-$choice/results.json ] || time $M evaluate --env ieee36 --agent $runs \
      --episodes 45 --checkpoint last --shield 16 --set act_rho=$act --set shield_act_rho=$act \
      --set shield_screen=8 --set shield_choice=$choice --workers 2 --set split=train $AUG \
      --out $out/shield16-$act-$choice
  done
done
for act in 0.85 0.95; do
  for choice in loading; do
    held=$X/ours-ieee36-held-$act-$choice
    acting="--shield-act-rho $act --shield-screen 8 --shield-choice $choice"
    [ $act = 0.85 ] || acting="--act-rho $act $acting"  # 0.85: the runs' own danger threshold
    mkdir -p $held/eval && ln -sfn ../ours-ieee36/runs $held/runs
    cp -r $X/ours-ieee36/eval/do-nothing $X/ours-ieee36/eval/greedy $held/eval/
    time $M compare $common --shields 16 $acting --out $held
  done
done
# ours+teacher's decision time at the chosen setting beside the experts', in one process (as choose.sh)
.venv/bin/python scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 --shield 16 --act-rho 0.95 \
  --shield-act-rho 0.95 --shield-screen 8 --run $X/ours-ieee36/runs/ours+teacher/seed-0 \
  --out $X/bench-ours-0.95-loading
