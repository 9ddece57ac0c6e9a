#!/usr/bin/env bash
# issue #12: ../choose-ieee36/screen.sh's procedure, unchanged, on ieee36-neurips, where the pure
# ours+teacher policy stays under the bar (../ours-neurips/: 562.5 as trained, 552.2 as its first 63
# training episodes chose).  Fixed before the run: the runs as ../ours-neurips/ours.sh trains them (the
# 40-episode teacher data of ../shield-choice/neurips.sh, 3 seeds x 10,000 grid steps, last.pt), the
# same 8 candidates, the same perturbation, M = 360, N = 45, the rule survival.  Then the held-out
# episodes with the choice, and every candidate held out as an ablation.  Run from the repository
# root; each step resumes what is done; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
C=experiments/choose-neurips
teacher=$C/teach-neurips
[ -f $teacher/card.yaml ] || time $M teach --env ieee36-neurips --episodes 40 --danger-rho 0.85 --workers 2 --out $teacher
time $M compare --env ieee36-neurips --teacher $teacher --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --methods ours+teacher \
  --references do-nothing,greedy --workers 2 --shields 0 --out $C/ours   # trains; pure held out as trained
runs=$(ls -d $C/ours/runs/ours+teacher/seed-* | paste -sd,)
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
time $M choose --env ieee36-neurips --agent "$runs" --episodes 45 --screen 360 --workers 2 $AUG \
  --try act_rho=null,0.95 --try gate=reward,actor --try gate_margin=0,1 --out $C/screened
[ -f $C/held-screened/results.json ] || time $M evaluate --env ieee36-neurips --agent "$runs" --episodes 9 \
  --workers 2 --acting $C/screened --out $C/held-screened
