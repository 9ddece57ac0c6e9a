#!/usr/bin/env bash
# run.sh's and run-keep.sh's 30 runs (experiments/noop-ieee36{,-keep}/runs, their last.pt), pure policies, on 45 augmented
# training episodes (../train-choice/'s protocol: a load and production factor 1 +- 0.1 per episode,
# 2 % noise, the start moved by up to 72 steps), beside doing nothing: the episodes on which a choice
# of the default noop_configs would be made (the held-out numbers of run.sh are an ablation, not a
# choice).  Fixed before it ran (2026-12-24); resumable per folder.  Run from the repository root
# after run.sh; MAGRID overrides the command.
set -euo pipefail
shopt -s nullglob
M="${MAGRID:-.venv/bin/magrid}"
X=experiments/noop-ieee36
out=$X/train-episodes
AUG="--set augment.enabled=true --set augment.scale_jitter=0.1 --set augment.noise=0.02 --set augment.offset_jitter=72"
time $M evaluate --env ieee36 --agent do-nothing --episodes 45 --workers 2 --set split=train $AUG \
  --out $out/do-nothing
for label in sac sac+unmasked sac+noop-keep safety-sac safety-sac+unmasked safety-sac+noop-keep; do
  dirs=($X/runs/$label/seed-* $X-keep/runs/$label/seed-*)  # nullglob: the folder that has them
  runs=$(IFS=,; echo "${dirs[*]}")
  time $M evaluate --env ieee36 --agent "$runs" --episodes 45 --checkpoint last --shield 0 --workers 2 \
    --set split=train $AUG --out $out/$label
done
