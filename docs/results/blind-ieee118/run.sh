#!/usr/bin/env bash
# issue #12: a blind test of `magrid choose --rule confident` on a grid its rule was not written on.
# The rule (5cc9d2f: a candidate displaces the runs' own setting only with a lead beyond noise on the
# same run-episodes, z one-sided 5 % with Bonferroni over the candidates) was written after the
# ieee36-neurips held-out numbers and read on ieee36 after its; here everything is fixed before
# anything runs, as in ../choose-ieee36/screen.sh and ../choose-neurips/screen.sh:
# - the runs: ../shield-ieee118/train.sh's recipe, safety-sac+teacher only (its ours+teacher learners
#   equalled these tensor for tensor: the refiner accepted none of 78 answers), so the compare's pure and
#   shielded rows are also a reproduction check of that folder;
# - the selection set: `--screen 360 --episodes 45`, the 45 of 360 training episodes (the shipped day
#   with the training seeds; unperturbed, as these runs trained) where doing nothing survives least;
# - the candidates: act_rho null (the grid's danger threshold, 0.99) or 1.0 (acting from an overload, as
#   0.95 is above the 0.85 the ieee36 runs trained at), gate reward or actor, gate_margin 0 or 1, the
#   runs' own setting as the base;
# - both rules on the same evaluations (survival, the default, played; confident by rerule.py, playing
#   nothing), then held out (9 episodes) with each choice.  What counts: the held-out mean survival of
#   each rule's choice against the bar of #12 (187.0: do-nothing 170.1 + a quarter of greedy's 237.6).
# Run from the repository root; each step resumes what is done; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
PY="${PYTHON:-.venv/bin/python}"
E=experiments/blind-ieee118
[ -f $E/teach/card.yaml ] || time $M teach --env ieee118 --episodes 200 --seed 3000 --out $E/teach
time $M compare --env ieee118 --methods safety-sac+teacher --teacher $E/teach --seeds 3 \
  --steps 10000 --shields 0,16 --gate actor --shield-act-rho 0.99 --shield-screen 8 --shield-unsafe 128 \
  --checkpoint last --set eval.every=0 --set refine.every=40 --workers 2 --out $E/compare
runs=$(ls -d $E/compare/runs/safety-sac+teacher/seed-* | paste -sd,)
time $M choose --env ieee118 --agent "$runs" --episodes 45 --screen 360 --workers 2 --set checkpoint=last \
  --try act_rho=null,1.0 --try gate=reward,actor --try gate_margin=0,1 --out $E/screened
$PY docs/results/choose-ieee36/rerule.py $E/screened $E/screened-confident confident
for rule in screened screened-confident; do
  [ -f $E/held-$rule/results.json ] || time $M evaluate --env ieee118 --agent "$runs" --episodes 9 \
    --workers 2 --acting $E/$rule --out $E/held-$rule
done
[ -f $E/held-references/results.json ] || time $M evaluate --env ieee118 --agent do-nothing,greedy \
  --episodes 9 --workers 2 --out $E/held-references
