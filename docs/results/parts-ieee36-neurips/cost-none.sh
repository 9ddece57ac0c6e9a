#!/usr/bin/env bash
# issue #12, after README.md's episode-5 finding (held out, so the idea comes from a held-out episode;
# the choice below is made on training episodes only): `shield_cost none`, the greedy expert's rule (a
# candidate qualifies when it does not end the game), as a fourth cost beside the three
# ../shield-cost/ chose among.  Fixed before it ran:
# - the choice: `magrid choose` on safety-sac+teacher's three runs of run.sh, the shield as run.sh's
#   (K = 16 from 0.95, the loading choice, 8 of the 16 from the DC screen, the expert's reserve of 128),
#   on the first 63 training episodes (the set ../shield-choice/neurips.sh chose the shield's setting
#   on), shield_cost paper (the runs' own, the base), metric, paper-then-metric and none, the rule
#   survival then SafetyCost;
# - held out: the three methods of run.sh shielded with the chosen cost (a compare beside the same
#   references), and with `none` as an ablation when it is not the one chosen.
# Run from the repository root after run.sh's first part; each step resumes what is done; MAGRID
# overrides the command.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
C=experiments/choose-neurips
E=experiments/parts-ieee36-neurips
runs=$(ls -d $E/pure/runs/safety-sac+teacher/seed-* | paste -sd,)
SHIELD="--set shield=16 --set act_rho=0.95 --set shield_act_rho=0.95 --set shield_screen=8 \
  --set shield_unsafe=128 --set shield_choice=loading"
time $M choose --env ieee36-neurips --agent "$runs" --episodes 63 --workers 2 $SHIELD \
  --try shield_cost=metric,paper-then-metric,none --out $E/cost-choice
chosen=$(.venv/bin/python -c "import yaml; print(yaml.safe_load(open('$E/cost-choice/choice.yaml'))['chosen'].get('shield_cost') or 'paper')")
echo "chosen shield_cost: $chosen"
common="--env ieee36-neurips --teacher $C/teach-neurips --seeds 3 --steps 10000 --danger-rho 0.85 \
  --checkpoint last --set eval.every=0 --set teacher.imitate_rho=1.0 --references do-nothing,greedy --workers 2 \
  --methods safety-sac,safety-sac+teacher,ours+teacher"
X=$E
source "$(dirname "$0")/../shield-cost/held.sh"  # held SOURCE NAME [flags]: pure's runs and references
for cost in $chosen none; do
  [ $cost = paper ] && continue  # run.sh's shielded compare
  held $E/pure shielded-$cost $common --gate reward --shields 16 --act-rho 0.95 --shield-act-rho 0.95 \
    --shield-screen 8 --shield-unsafe 128 --shield-choice loading --shield-cost $cost
done
