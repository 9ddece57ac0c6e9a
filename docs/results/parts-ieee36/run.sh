#!/usr/bin/env bash
# issue #12's ablation on ieee36 in one experiment, on one recipe: safety-sac and ours, each with and
# without the teacher, pure and shielded, beside doing nothing and greedy measured in the same folder
# (the table the issue asks for: each part's effect as an ablation).  Everything below was fixed before
# it ran, from choices made earlier on training episodes:
# - the recipe of ../choose-ieee36/ (3 seeds x 10,000 grid steps, danger 0.85, the last checkpoint, the
#   teacher's data of ../dagger-ieee36/ pooled with its DAgger round, teacher.imitate_rho 1.0, a buffer
#   of 12,000) for all four methods; the two taught ones are that folder's runs (trained 2026-12-23 on
#   this recipe), linked rather than trained again, the untaught ones trained here;
# - pure as trained (the reward critic's gate from max rho 0.85);
# - pure as ../choose-ieee36/'s screened choice set it for both taught methods (the actors' gate from
#   0.95), the same setting for the untaught runs, where nothing chose it;
# - shielded (K = 16) as the training episodes chose for safety-sac+teacher (../shield-choice/: acting
#   from 0.95, 8 of the 16 from the DC screen, the safety choice; ../shield-cost/: the metric's cost),
#   every method alike.
# Run from the repository root; each step resumes what is done; MAGRID overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
D=experiments/dagger-ieee36
C=experiments/choose-ieee36
E=experiments/parts-ieee36
mkdir -p $E/pure/runs
for taught in "safety-sac+teacher $D/aggregated" "ours+teacher $C/ours"; do
  set -- $taught
  [ -e $E/pure/runs/$1 ] || ln -s "$(realpath $2/runs/$1)" $E/pure/runs/$1
done
common="--env ieee36 --methods safety-sac,safety-sac+teacher,ours,ours+teacher \
  --teacher $D/teach-expert $D/teach-dagger1 --seeds 3 --steps 10000 --danger-rho 0.85 --checkpoint last \
  --set eval.every=0 --set teacher.imitate_rho=1.0 --set sac.buffer_size=12000 --workers 2"
time $M compare $common --gate reward --shields 0 --out $E/pure   # trains the untaught runs
X=$E
source "$(dirname "$0")/../shield-cost/held.sh"  # held SOURCE NAME [flags]: pure's runs and references
held $E/pure pure-chosen $common --gate actor --act-rho 0.95 --shields 0
held $E/pure shielded $common --gate reward --shields 16 --act-rho 0.95 --shield-act-rho 0.95 --shield-screen 8 \
  --shield-choice safety --shield-cost metric
