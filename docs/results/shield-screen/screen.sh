#!/usr/bin/env bash
# issue #12: how much of the shield's K should come from the DC screen rather than the critics?
# (shield_screen: 0 the critics only, 8 half, the setting of every earlier result, 16 the screen only
# beside the policy's own choice; before b9073cc a share above half gave half.)  The runs and the
# acting settings ../shield-choice/ chose on training episodes: ieee36 the D0+D1 safety-sac+teacher
# runs of ../dagger-ieee36/ from 0.95 with the safety choice, no reserve, on the 45 augmented training
# episodes; ieee36-neurips the safety-sac+teacher runs of ../shield-choice/neurips.sh from 0.95 with the
# loading choice and the expert's reserve (shield_unsafe 128), on the first 63 training episodes.  The
# share 8 is ../shield-choice/'s evaluations (unchanged code for shares up to half).  Then every share
# held out (the chosen one and the others as ablations).  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
C=experiments/shield-choice
X=experiments/shield-screen
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
ieee36_runs=$(ls -d experiments/dagger-ieee36/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
neurips_runs=$(ls -d $C/neurips/runs/safety-sac+teacher/seed-* | paste -sd,)
for share in 0 16; do
  out=$X/ieee36-aug45/shield16-screen$share
  [ -f $out/results.json ] || time $M evaluate --env ieee36 --agent $ieee36_runs --episodes 45 \
    --checkpoint last --shield 16 --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=$share \
    --set shield_choice=safety --workers 2 --set split=train $AUG --out $out
done
for share in 0 16; do
  out=$X/neurips-train63/shield16-screen$share
  [ -f $out/results.json ] || time $M evaluate --env ieee36-neurips --agent $neurips_runs --episodes 63 \
    --checkpoint last --shield 16 --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=$share \
    --set shield_unsafe=128 --set shield_choice=loading --workers 2 --set split=train --out $out
done
held() {  # held GRID_SOURCE NAME [compare flags]: runs linked, references copied
  source=$1 name=$2; shift 2
  mkdir -p $X/$name/eval && ln -sfn ../../../$source/runs $X/$name/runs
  cp -r $source/eval/do-nothing $source/eval/greedy $X/$name/eval/
  time $M compare "$@" --references do-nothing,greedy --workers 2 --out $X/$name
}
for share in 0 16; do
  held experiments/dagger-ieee36/aggregated ieee36-held-screen$share --env ieee36 --seeds 3 --steps 10000 \
    --danger-rho 0.85 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
    --set sac.buffer_size=12000 --methods safety-sac+teacher \
    --teacher experiments/dagger-ieee36/teach-expert experiments/dagger-ieee36/teach-dagger1 \
    --shields 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen $share --shield-choice safety
  held $C/neurips neurips-held-screen$share --env ieee36-neurips --teacher $C/teach-neurips --seeds 3 \
    --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
    --methods safety-sac+teacher --shields 16 --shield-screen $share --shield-unsafe 128 --act-rho 0.95 \
    --shield-act-rho 0.95
done
