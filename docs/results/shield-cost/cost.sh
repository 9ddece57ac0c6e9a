#!/usr/bin/env bash
# issue #12: which safety cost must a shielded candidate not raise over keep's?  `paper` (every earlier
# result) is the paper's C, weighted 0.9 to the fraction of buses out of band; `metric` is the step's
# share of the SafetyCost metric the tables report, weighted 0.9 to any overloaded line.  On
# ieee36-neurips the greedy expert outlives the shield by ending overloads with moves that put one more
# bus out of band, which `paper` refuses (held-out episodes 4 and 8 of ../ours-neurips/).  The runs and
# acting settings ../shield-choice/ and ../ours-neurips/ chose, `shield_cost` the one change: first on
# the training episodes that chose them (the `paper` side is those evaluations), then held out.  Run
# from the repository root.
set -euo pipefail
M=.venv/bin/magrid
C=experiments/shield-choice
O=experiments/ours-neurips
X=experiments/shield-cost
neurips_safety=$(ls -d $C/neurips/runs/safety-sac+teacher/seed-* | paste -sd,)
neurips_ours=$(ls -d $O/pure/runs/ours+teacher/seed-* | paste -sd,)
neurips_acting="--checkpoint last --shield 16 --set act_rho=0.95 --set shield_act_rho=0.95 \
  --set shield_screen=8 --set shield_unsafe=128 --set shield_choice=loading --set shield_cost=metric"
for method in safety ours; do
  runs=neurips_$method
  out=$X/neurips-train63/$method-metric
  [ -f $out/results.json ] || time $M evaluate --env ieee36-neurips --agent ${!runs} --episodes 63 \
    $neurips_acting --workers 2 --set split=train --out $out
done
source "$(dirname "$0")/held.sh"  # held SOURCE NAME [compare flags]
neurips="--env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --shields 16 --act-rho 0.95 \
  --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 --shield-choice loading --shield-cost metric"
held $C/neurips neurips-held-safety-metric $neurips --methods safety-sac+teacher
held $O/pure neurips-held-ours-metric $neurips --methods ours+teacher
# ieee36: the D0+D1 runs of ../dagger-ieee36/ (safety-sac+teacher, the safety choice) and ours+teacher
# of ../shield-choice/ours.sh (the loading choice), from 0.95, 8 of K from the screen, no reserve, on
# the 45 augmented training episodes
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
D=experiments/dagger-ieee36
ieee36_safety=$(ls -d $D/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
ieee36_ours=$(ls -d $C/ours-ieee36/runs/ours+teacher/seed-* | paste -sd,)
for method in safety ours; do
  runs=ieee36_$method choice=safety
  [ $method = ours ] && choice=loading
  out=$X/ieee36-aug45/$method-metric
  [ -f $out/results.json ] || time $M evaluate --env ieee36 --agent ${!runs} --episodes 45 \
    --checkpoint last --shield 16 --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=8 \
    --set shield_choice=$choice --set shield_cost=metric --workers 2 --set split=train $AUG --out $out
done
ieee36="--env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 --teacher $D/teach-expert $D/teach-dagger1 \
  --shields 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-cost metric"
held $D/aggregated ieee36-held-safety-metric $ieee36 --methods safety-sac+teacher --shield-choice safety
held $C/ours-ieee36 ieee36-held-ours-metric $ieee36 --methods ours+teacher --shield-choice loading
# ieee36's chosen setting, metric, for its decision time: the same 24 danger states of the evaluation
# episodes as ../shield-choice/'s benches, the shield beside the fast and the exhaustive greedy in one
# process (scripts/bench_step.py)
for method in safety ours; do
  run=$D/aggregated/runs/safety-sac+teacher/seed-0 choice=safety
  [ $method = ours ] && run=$C/ours-ieee36/runs/ours+teacher/seed-0 choice=loading
  out=$X/bench-ieee36-$method-metric
  if [ ! -f $out.txt ]; then  # an if, not `[ -f ] || { ... }`: set -e stops a failed bench only here
    .venv/bin/python scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 \
      --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-choice $choice \
      --shield-cost metric --run $run --out $out | tee $out.txt.part
    mv $out.txt.part $out.txt
  fi
done
