#!/usr/bin/env bash
# issue #12: screen.sh's procedure, unchanged, for the paper's method with the teacher (ours+teacher:
# Safety-SAC and the LLM refiner on the embedded SmolLM2), trained as ../shield-choice/ours.sh trains
# it (the same D0+D1 data as run.sh's runs, 3 seeds x 10,000 grid steps), so the screened choice is
# tested on runs it was not devised on.  Doing nothing's screen and its 45 kept episodes are the same
# evaluations as screen.sh's (same episodes, seeds and perturbation; no trained run), so they are
# copied, not played again.  Run after run.sh and screen.sh; each step resumes what is done.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
X=experiments/dagger-ieee36
C=experiments/choose-ieee36
common="--env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 --methods ours+teacher \
  --teacher $X/teach-expert $X/teach-dagger1 --shields 0 --gate reward --workers 2"
time $M compare $common --out $C/ours   # trains; the pure policy held out as the runs act by default
runs=$(ls -d $C/ours/runs/ours+teacher/seed-* | paste -sd,)
mkdir -p $C/ours-screened
for reference in screen do-nothing; do  # do-nothing/: only in choices made before efd8f6f (the screen is it)
  [ -d $C/ours-screened/$reference ] || [ ! -d $C/screened/$reference ] || cp -r $C/screened/$reference $C/ours-screened/
done
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
time $M choose --env ieee36 --agent "$runs" --episodes 45 --screen 360 --workers 2 $AUG --try act_rho=null,0.95 \
  --try gate=reward,actor --try gate_margin=0,1 --out $C/ours-screened
[ -f $C/held-ours-screened/results.json ] || time $M evaluate --env ieee36 --agent "$runs" --episodes 9 \
  --workers 2 --acting $C/ours-screened --out $C/held-ours-screened
