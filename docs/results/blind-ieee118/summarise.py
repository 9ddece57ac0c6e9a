"""The README's held-out table of every candidate (held-all.sh) beside its figure on the selection set:

python docs/results/blind-ieee118/summarise.py [experiments/blind-ieee118]
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

import yaml

if __name__ == "__main__":
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "experiments/blind-ieee118")
    choice = yaml.safe_load((folder / "screened" / "choice.yaml").read_text())
    references = json.loads((folder / "held-references" / "results.json").read_text())["results"]
    nothing = {(e["scenario"], e["seed"]): e["survival_steps"] for e in references["do-nothing"]["episodes"]}
    print(
        "| setting | selection set: survival | held out: survival (per seed) | SafetyCost "
        "| lost episodes longer / shorter |"
    )
    print("|---|---|---|---|---|")
    for index, row in enumerate(choice["candidates"]):
        held = json.loads((folder / "held-all" / str(index) / "results.json").read_text())
        blocks = held["results"].values()
        survival = [b["mean"]["survival_steps"] for b in blocks]
        cost = statistics.mean(b["mean"]["safety_cost"] for b in blocks)
        episodes = [e for b in blocks for e in b["episodes"]]
        longer = sum(e["survival_steps"] > nothing[(e["scenario"], e["seed"])] for e in episodes)
        shorter = sum(e["survival_steps"] < nothing[(e["scenario"], e["seed"])] for e in episodes)
        per_seed = ", ".join(f"{v:.1f}" for v in survival)
        print(
            f"| {row['label']} | {row['survival_steps']:.2f} | {statistics.mean(survival):.1f} ± "
            f"{statistics.pstdev(survival):.1f} ({per_seed}) | {cost:.3f} | {longer} / {shorter} |"
        )
