#!/usr/bin/env bash
# issue #12: the paper's method with the teacher (ours+teacher: Safety-SAC and the LLM refiner, the
# embedded SmolLM2) on ieee36-neurips, the one grid of the issue it had not been measured on: trained
# as ../shield-choice/neurips.sh trains safety-sac+teacher (its 40-episode teacher data, 3 seeds x
# 10,000 grid steps, last.pt), the pure policy held out, then shielded as the training episodes chose
# for safety-sac+teacher on this grid (../shield-choice/: from 0.95 with the loading choice and the
# expert's reserve; ../shield-screen/: the DC screen's share of K, SCREEN below).  Not chosen again on
# ours' own training episodes (a shielded evaluation of 189 of them takes 10-18 min here): carried over.
# Run from the repository root.
set -euo pipefail
SCREEN=${SCREEN:-8}
M=.venv/bin/magrid
C=experiments/shield-choice
X=experiments/ours-neurips
common="--env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --methods ours+teacher \
  --references do-nothing,greedy --workers 2"
mkdir -p $X/pure/eval && cp -rn $C/neurips/eval/do-nothing $C/neurips/eval/greedy $X/pure/eval/  # same episodes
time $M compare $common --shields 0 --out $X/pure   # trains; the pure policy held out
held=$X/held-0.95-screen$SCREEN
mkdir -p $held/eval && ln -sfn ../pure/runs $held/runs
cp -rn $C/neurips/eval/do-nothing $C/neurips/eval/greedy $held/eval/
time $M compare $common --shields 16 --shield-screen $SCREEN --shield-unsafe 128 --act-rho 0.95 \
  --shield-act-rho 0.95 --out $held
