#!/bin/bash
# ieee36-neurips: the pure policy's acting threshold on the training window (3 seeds of it), per run
cd /work/main
for s in 0 1 2; do
  for r in 0.85 0.95; do
    out=experiments/act-rho/neurips/seed-$s/act-$r
    [ -f $out/results.json ] || .venv/bin/magrid evaluate --env ieee36-neurips --agent experiments/valid-ieee36-neurips/runs/safety-sac+teacher/seed-$s --checkpoint best --episodes 3 --set split=train --set act_rho=$r --out $out > /dev/null 2>&1
  done
done
