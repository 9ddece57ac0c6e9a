#!/usr/bin/env bash
# The ablation beside screen.sh's choice: every candidate `magrid choose` played, held out the same way
# (the 9 evaluation episodes, the 3 runs), so what the choice on training episodes left on the table
# shows.  Not the claim: the claim is the chosen one (screen.sh's held-screened).  Run after screen.sh.
set -euo pipefail
M="${MAGRID:-.venv/bin/magrid}"
C=experiments/choose-neurips
runs=$(ls -d $C/ours/runs/ours+teacher/seed-* | paste -sd,)
.venv/bin/python - "$C/screened/choice.yaml" > /tmp/choose-neurips-candidates.txt <<'PY'
import sys, yaml
for i, row in enumerate(yaml.safe_load(open(sys.argv[1]))["candidates"]):
    flags = " ".join(f"--set {k}={'null' if v is None else str(v).lower()}" for k, v in row["options"].items())
    print(f"{i}\t{flags}")
PY
while IFS=$'\t' read -r i flags; do
  [ -f $C/held-all/$i/results.json ] || $M evaluate --env ieee36-neurips --agent "$runs" --episodes 9 \
    --workers 2 $flags --out $C/held-all/$i > /dev/null
done < /tmp/choose-neurips-candidates.txt
