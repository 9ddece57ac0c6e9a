#!/usr/bin/env bash
# issue #12: the choice of run.sh again, on a selection set where doing nothing fails more often.  On
# run.sh's 45 augmented training episodes doing nothing loses 4 and no setting outlives it on any, so
# the eight settings differ by 0.03 steps.  Here `magrid choose --screen 360` plays doing nothing on 360
# augmented training episodes (the same perturbation) and the candidates only the 45 on which it
# survives least, then is most often in danger.  The rule is set before the run: survival (the
# default), as in run.sh.  Then the held-out episodes with the choice.  Run after run.sh's runs exist
# (remade exactly as run.sh makes them); each step resumes what is done; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
X=experiments/dagger-ieee36
C=experiments/choose-ieee36
runs=$(ls -d $X/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
time $M choose --env ieee36 --agent "$runs" --episodes 45 --screen 360 --workers 2 $AUG --try act_rho=null,0.95 \
  --try gate=reward,actor --try gate_margin=0,1 --out $C/screened
[ -f $C/held-screened/results.json ] || time $M evaluate --env ieee36 --agent "$runs" --episodes 9 --workers 2 \
  --acting $C/screened --out $C/held-screened
[ -f $C/held-references/results.json ] || time $M evaluate --env ieee36 --agent do-nothing,greedy \
  --episodes 9 --workers 2 --out $C/held-references
