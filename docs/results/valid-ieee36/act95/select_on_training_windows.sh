#!/bin/bash
# choose the pure policy's execution settings on the 7 training windows (split=train), per run:
# the loading it acts at (the run's 0.85, or 0.95) and the gate (reward critic, or the Lagrangian)
cd /work/main
for label in "$@"; do
for s in 0 1 2; do
  for r in 0.85 0.95; do
    for g in reward lagrangian; do
      out=experiments/act-rho/train/$label/seed-$s/act-$r-$g
      [ -f $out/results.json ] || .venv/bin/magrid evaluate --env ieee36 --agent experiments/valid-ieee36/runs/$label/seed-$s --checkpoint best --episodes 7 --set split=train --set act_rho=$r --set gate=$g --out $out > /dev/null 2>&1
    done
  done
done
done
