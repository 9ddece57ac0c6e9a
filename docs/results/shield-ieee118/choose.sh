#!/usr/bin/env bash
# issue #12 on ieee118: how train.sh's runs act, chosen on training episodes (the shipped day with the
# training seeds; N episodes, the references beside them), then held out, every setting (the chosen one
# and the others as ablations), then the chosen shield's decision time beside the experts in one process.
# - the pure policy's gate: the actors (as trained; ../imit-gate-choice.md chose them on this grid) or
#   the reward critic;
# - the shield (K = 16, 8 from the DC screen, the expert's reserve of 128, the actors ranking): from
#   where it acts (shield_act_rho 0.99, the grid's danger threshold, as train.sh's compare evaluates; or
#   1.0, keep's forecast overload, the default when this ran) and which safety cost a candidate must not raise
#   (shield_cost paper, the default; metric; paper-then-metric).
# The rule, fixed before any of it ran: the longest mean survival over the 3 runs, then the lower
# SafetyCost.  Where ours+teacher's learners equal safety-sac+teacher's tensor for tensor (its refiner
# accepted nothing), ours acts exactly as safety-sac does and is not evaluated again.  Run from the
# repository root after train.sh; MAGRID / PYTHON override the commands.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
PY="${PYTHON:-.venv/bin/python}"
N="${N:-18}"
E=experiments/shield-ieee118
T=$E/train$N
HERE=docs/results/shield-ieee118
runs_safety=$(ls -d $E/compare/runs/safety-sac+teacher/seed-* | paste -sd,)
runs_ours=$(ls -d $E/compare/runs/ours+teacher/seed-* | paste -sd,)
train() {  # train OUT AGENTS [evaluate flags]: one evaluation on the training episodes
  out=$T/$1 agents=$2; shift 2
  [ -f $out/results.json ] || time $M evaluate --env ieee118 --agent $agents --episodes $N --workers 2 \
    --set split=train --out $out "$@"
}
train do-nothing do-nothing
train greedy greedy
methods="safety ours"
$PY $HERE/summarise.py same-learners && methods=safety
for method in $methods; do
  runs=runs_$method
  for gate in actor reward; do
    train $method-pure-$gate ${!runs} --checkpoint last --shield 0 --set gate=$gate
  done
  for act in 0.99 1.0; do
    for cost in paper metric paper-then-metric; do
      train $method-shield16-$act-$cost ${!runs} --checkpoint last --shield 16 --set gate=actor \
        --set shield_act_rho=$act --set shield_screen=8 --set shield_unsafe=128 --set shield_cost=$cost
    done
  done
done
$PY $HERE/summarise.py choose $T > $E/chosen.txt  # lines: METHOD GATE ACT COST
cat $E/chosen.txt
# held out: compares of the trained runs (linked; the references copied), every setting
source docs/results/shield-cost/held.sh  # held SOURCE NAME [compare flags], into $X/NAME
X=$E
flags="--env ieee118 --teacher $E/teach --seeds 3 --steps 10000 --checkpoint last --set eval.every=0 \
  --set refine.every=40"
for method in $methods; do
  runs_of=safety-sac+teacher
  [ $method = ours ] && runs_of=ours+teacher
  held $E/compare held-$method-pure-reward $flags --methods $runs_of --shields 0 --gate reward
  for act in 0.99 1.0; do
    for cost in paper metric paper-then-metric; do
      [ $act-$cost = 0.99-paper ] && continue  # train.sh's compare
      held $E/compare held-$method-shield16-$act-$cost $flags --methods $runs_of --shields 16 --gate actor \
        --shield-act-rho $act --shield-screen 8 --shield-unsafe 128 --shield-cost $cost
    done
  done
done
# the chosen shields' decision time on 12 danger states of the evaluation episodes, beside the fast
# and the exhaustive greedy, in one process (as ../imit-ieee118/)
while read -r method gate act cost; do
  runs_of=safety-sac+teacher
  [ $method = ours ] && runs_of=ours+teacher
  out=$E/bench-$method-$act-$cost
  if [ ! -f $HERE/bench-$method-$act-$cost.txt ]; then  # an if: set -e stops a failed bench only here
    $PY scripts/bench_step.py --env ieee118 --steps 150 --states 12 --slow-states 2 \
      --run $E/compare/runs/$runs_of/seed-0 --shield 16 --shield-act-rho $act --shield-screen 8 \
      --shield-unsafe 128 --shield-cost $cost --gate actor --checkpoint last --out $out < /dev/null \
      | tee $out.txt.part
    mv $out.txt.part $HERE/bench-$method-$act-$cost.txt
  fi
done < $E/chosen.txt
$PY $HERE/summarise.py tables $T > $HERE/tables-summary.md
