"""The README's held-out table of every candidate (held-all.sh) beside its figure on the selection set:

python docs/results/blind-ieee118/summarise.py [experiments/blind-ieee118]
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

from magrid.experiments.choose import candidate_figures

if __name__ == "__main__":
    folder = Path(sys.argv[1] if len(sys.argv) > 1 else "experiments/blind-ieee118")
    choice = yaml.safe_load((folder / "screened" / "choice.yaml").read_text())
    references = json.loads((folder / "held-references" / "results.json").read_text())["results"]
    print(
        "| setting | selection set: survival | held out: survival (per seed) | SafetyCost "
        "| lost episodes longer / shorter |"
    )
    print("|---|---|---|---|---|")
    for index, row in enumerate(choice["candidates"]):
        held = json.loads((folder / "held-all" / str(index) / "results.json").read_text())
        f = candidate_figures(held, references["do-nothing"])  # as magrid choose counts them, held out
        per_seed = ", ".join(f"{v:.1f}" for v in f["survival_per_run"])
        print(
            f"| {row['label']} | {row['survival_steps']:.2f} | {f['survival_steps']:.1f} ± "
            f"{f['survival_std']:.1f} ({per_seed}) | {f['safety_cost']:.3f} | "
            f"{f['run_episodes_longer_than_do_nothing']} / {f['run_episodes_shorter_than_do_nothing']} |"
        )
