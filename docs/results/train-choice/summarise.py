"""The selection sets' tables for docs/results/train-choice/ (run from the repository root)."""

import json
import sys
from pathlib import Path

import numpy as np

root = Path("experiments/hard-choice")


def runs_row(path: Path) -> tuple[str, str, list[float], list[float]]:
    r = json.loads((path / "results.json").read_text())
    blocks = list(r["results"].values())
    surv = [b["mean"]["survival_steps"] for b in blocks]
    cost = [b["mean"]["safety_cost"] for b in blocks]
    return path.name, str(len(blocks[0]["episodes"])), surv, cost


def table(folder: str) -> str:
    lines = [
        "| setting | episodes | survival (mean ± std over runs) | per run | SafetyCost |",
        "|---|---|---|---|---|",
    ]
    for path in sorted((root / folder).iterdir()):
        if not (path / "results.json").exists():
            continue
        name, n, surv, cost = runs_row(path)
        per = ", ".join(f"{s:.1f}" for s in surv)
        lines.append(
            f"| {name} | {n} | {np.mean(surv):.1f} ± {np.std(surv):.1f} | {per} | {np.mean(cost):.3f} |"
        )
    return "\n".join(lines)


for folder in sys.argv[1:]:
    print(f"### {folder}\n\n{table(folder)}\n")
