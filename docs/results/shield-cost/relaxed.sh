#!/usr/bin/env bash
# issue #12, after cost.sh: `paper-then-metric`, the paper's C where it leaves some candidate below the
# line limits and the metric's share as well where every candidate it admits still overloads a line
# (cost.sh: `metric` everywhere lengthens survival on ieee36-neurips at a SafetyCost over greedy's).
# The same runs, settings and episodes as cost.sh: training episodes first, then held out.  First a
# check that the shield's rewritten decision (the three rules in one pass) decides `paper` as before:
# ieee36-neurips ours+teacher held out with `paper` again (../../ours-neurips/held-0.95-screen8).
# Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
C=experiments/shield-choice
O=experiments/ours-neurips
D=experiments/dagger-ieee36
X=experiments/shield-cost
source "$(dirname "$0")/held.sh"  # held SOURCE NAME [compare flags]
neurips="--env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --shields 16 --act-rho 0.95 \
  --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 --shield-choice loading"
held $O/pure neurips-held-ours-paper-again $neurips --methods ours+teacher --shield-cost paper
neurips_safety=$(ls -d $C/neurips/runs/safety-sac+teacher/seed-* | paste -sd,)
neurips_ours=$(ls -d $O/pure/runs/ours+teacher/seed-* | paste -sd,)
for method in safety ours; do
  runs=neurips_$method
  out=$X/neurips-train63/$method-paper-then-metric
  [ -f $out/results.json ] || time $M evaluate --env ieee36-neurips --agent ${!runs} --episodes 63 \
    --checkpoint last --shield 16 --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=8 \
    --set shield_unsafe=128 --set shield_choice=loading --set shield_cost=paper-then-metric \
    --workers 2 --set split=train --out $out
done
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
ieee36_safety=$(ls -d $D/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
ieee36_ours=$(ls -d $C/ours-ieee36/runs/ours+teacher/seed-* | paste -sd,)
for method in safety ours; do
  runs=ieee36_$method choice=safety
  [ $method = ours ] && choice=loading
  out=$X/ieee36-aug45/$method-paper-then-metric
  [ -f $out/results.json ] || time $M evaluate --env ieee36 --agent ${!runs} --episodes 45 \
    --checkpoint last --shield 16 --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=8 \
    --set shield_choice=$choice --set shield_cost=paper-then-metric --workers 2 --set split=train $AUG \
    --out $out
done
held $C/neurips neurips-held-safety-paper-then-metric $neurips --methods safety-sac+teacher \
  --shield-cost paper-then-metric
held $O/pure neurips-held-ours-paper-then-metric $neurips --methods ours+teacher --shield-cost paper-then-metric
ieee36="--env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 --teacher $D/teach-expert $D/teach-dagger1 \
  --shields 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-cost paper-then-metric"
held $D/aggregated ieee36-held-safety-paper-then-metric $ieee36 --methods safety-sac+teacher --shield-choice safety
held $C/ours-ieee36 ieee36-held-ours-paper-then-metric $ieee36 --methods ours+teacher --shield-choice loading
# ieee36 ours+teacher's chosen setting (paper-then-metric), its decision time as cost.sh's benches
out=$X/bench-ieee36-ours-paper-then-metric
if [ ! -f $out.txt ]; then  # an if, not `[ -f ] || { ... }`: set -e stops a failed bench only here
  .venv/bin/python scripts/bench_step.py --env ieee36 --states 24 --slow-states 4 \
    --shield 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 --shield-choice loading \
    --shield-cost paper-then-metric --run $C/ours-ieee36/runs/ours+teacher/seed-0 --out $out \
    | tee $out.txt.part
  mv $out.txt.part $out.txt
fi
# the same check as the first one for the safety choice's ranking path (run after the bench): ieee36
# safety-sac+teacher held out with `paper` again (../shield-choice/ieee36-held-0.95-safety)
held $D/aggregated ieee36-held-safety-paper-again --env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 \
  --teacher $D/teach-expert $D/teach-dagger1 --shields 16 --act-rho 0.95 --shield-act-rho 0.95 \
  --shield-screen 8 --shield-cost paper --methods safety-sac+teacher --shield-choice safety
