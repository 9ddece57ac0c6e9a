#!/usr/bin/env bash
# issue #12, after ours.sh: ours+teacher's pure policy on ieee36-neurips from the checkpoint its own
# training windows choose.  ours.sh's runs kept only last.pt, and their training curve falls over the
# last 1,500 grid steps; these runs are the same (same teacher data, seeds, budget; the evaluation
# during training draws none of the run's random numbers) with an evaluation every 1,000 grid steps on
# the training windows doing nothing survives least (eval.split validation, the default), best.pt the
# best of them.  Held out with best.pt, then with last.pt (ours.sh's figure, as a check that the runs
# are the same).  Run from the repository root.
set -euo pipefail
M=.venv/bin/magrid
C=experiments/shield-choice
X=experiments/ours-neurips-best
common="--env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
  --set eval.every=1000 --set teacher.imitate_rho=1.0 --methods ours+teacher \
  --references do-nothing,greedy --workers 2 --shields 0"
mkdir -p $X/pure-best/eval && cp -rn $C/neurips/eval/do-nothing $C/neurips/eval/greedy $X/pure-best/eval/
time $M compare $common --checkpoint best --out $X/pure-best   # trains; best.pt held out
mkdir -p $X/pure-last/eval && ln -sfn ../pure-best/runs $X/pure-last/runs
cp -rn $C/neurips/eval/do-nothing $C/neurips/eval/greedy $X/pure-last/eval/
time $M compare $common --checkpoint last --out $X/pure-last
