#!/usr/bin/env bash
# A DAgger round for the loading critic on ieee36-neurips (issue #12).  The pure policy acts by its
# loading critic's ranking, and the critic learned only from states the expert's own play reached;
# readings of lost held-out episodes (../teacher-size-neurips/README.md) show it ranking a move first
# that the simulation says raises the worst line.  DAgger (Ross et al. 2011; binbinchen's junior /
# senior, CurriculumAgent) gives it the states its own choices lead to, each labelled with every
# legal configuration's simulated outcome.  Since 2026-12-25 (fifth session) `teach --policy` rolls
# in with the run's own gate (here the loading critic) from the loading it is evaluated at; before,
# a roll-in always picked by the reward critic.  Written and committed before anything below ran.
# Fixed before it ran:
# - the roll-in run: the current recipe's seed 0 (../teacher-size-neurips/run-buffer.sh's runs:
#   160 teacher episodes, a buffer that holds them, margin 0 chosen), its last checkpoint, acting from
#   0.95 as the compares evaluate it, deciding half the decisions (--expert-share 0.5, the default);
# - 80 new training episodes (seed 5000; the 160 used seed 1000), danger threshold 0.85 and
#   --all-candidates, as the 160;
# - runs: run-buffer.sh's compare unchanged but for the data (the 160 episodes and the roll-in's,
#   aggregated: --teacher A B) and sac.buffer_size set to hold every decision of both;
# - the gate margin chosen on the same 24 training episodes per run among 0, 0.02, 0.05, 0.1;
# - the answer: DAgger's chosen setting against the recipe's 494.42 on those training episodes (mean
#   over its 3 runs; SafetyCost on a tie).  If it survives longer there, its held-out rows become the
#   recipe's ieee36-neurips rows; else they are an ablation.
# Run from the repository root after ../teacher-size-neurips/run-buffer.sh; resumes what is done;
# MAGRID overrides the magrid command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
T=experiments/teacher-size-neurips
E=experiments/dagger-loading-neurips
mkdir -p $E
time $M teach --env ieee36-neurips --episodes 80 --seed 5000 --danger-rho 0.85 --workers 2 \
  --all-candidates --policy $T/buffer/runs/safety-sac+teacher+loading/seed-0 --policy-act-rho 0.95 \
  --out $E/dagger1
size=$(( $(grep -m1 '^transitions:' $T/teach/card.yaml | cut -d' ' -f2) \
       + $(grep -m1 '^transitions:' $E/dagger1/card.yaml | cut -d' ' -f2) ))
echo "buffer: $size decisions"
time $M compare --env ieee36-neurips --teacher $T/teach $E/dagger1 --seeds 3 --steps 10000 \
  --danger-rho 0.85 --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 \
  --set sac.lr_loading=1e-3 --set sac.buffer_size=$size \
  --methods safety-sac+teacher+loading --references do-nothing,reconnect,greedy --workers 2 \
  --act-rho 0.95 --shields 0,16 --shield-act-rho 0.95 --shield-screen 8 --shield-unsafe 128 \
  --shield-choice loading --shield-cost paper \
  --choose gate_margin=0,0.02,0.05,0.1 --choose-episodes 24 --out $E/compare
