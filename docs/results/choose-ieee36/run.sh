#!/usr/bin/env bash
# issue #12: `magrid choose` on ieee36, the bar grid.  The D0+D1 safety-sac+teacher runs remade exactly as
# ../dagger-ieee36/run.sh made them (the expert's 300 training episodes, 3 seeds, one DAgger round,
# the pooled data, 3 seeds), then their pure policy's acting options chosen by `magrid choose` on
# ../train-choice/'s 45 augmented training episodes: where it acts (null: its danger threshold, 0.85; or 0.95)
# x the gate (reward, actor) x a gate margin (0, as trained; 1), so the hand-made choice of
# ../shield-choice/pure.sh is redone by the command and the margin, never tried on ieee36, is tried
# beside it.  Then the held-out episodes with the choice (`magrid evaluate --acting`), the references
# in the same folder.  Run from the repository root; each step resumes what is done; MAGRID overrides
# the command (a snapshot of the code).
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
X=experiments/dagger-ieee36
C=experiments/choose-ieee36
[ -f $X/teach-expert/card.yaml ] || time $M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 \
  --workers 2 --out $X/teach-expert
common="--env ieee36 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last --set eval.every=0 \
  --set teacher.imitate_rho=1.0 --methods safety-sac+teacher --shields 0 --gate reward --workers 2"
time $M compare $common --teacher $X/teach-expert --out $X/expert
[ -f $X/teach-dagger1/card.yaml ] || time $M teach --env ieee36 --episodes 300 --seed 3000 --danger-rho 0.85 \
  --workers 2 --policy $X/expert/runs/safety-sac+teacher/seed-0 --expert-share 0.5 --out $X/teach-dagger1
time $M compare $common --teacher $X/teach-expert $X/teach-dagger1 --set sac.buffer_size=12000 \
  --out $X/aggregated
runs=$(ls -d $X/aggregated/runs/safety-sac+teacher/seed-* | paste -sd,)
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
time $M choose --env ieee36 --agent "$runs" --episodes 45 --workers 2 $AUG --try act_rho=null,0.95 \
  --try gate=reward,actor --try gate_margin=0,1 --out $C/choice
[ -f $C/held-chosen/results.json ] || time $M evaluate --env ieee36 --agent "$runs" --episodes 9 --workers 2 \
  --acting $C/choice --out $C/held-chosen
[ -f $C/held-references/results.json ] || time $M evaluate --env ieee36 --agent do-nothing,greedy \
  --episodes 9 --workers 2 --out $C/held-references
