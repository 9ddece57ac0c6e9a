"""Held-out survival and SafetyCost of this folder's runs beside the references (repository root):

    python docs/results/maskfix-ieee36/plot.py

Reads the compares' ``results.json`` (experiments/fix-ieee36, fix-shield-ieee36, dagger-ieee36 and,
for before the fix, ../forecast/'s experiments/fc-ieee36); writes ``maskfix.png`` beside this script.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).parent
ROWS = [  # (label, compare folder, method)
    ("do-nothing", "fix-ieee36", "do-nothing"),
    ("greedy", "fix-ieee36", "greedy"),
    ("pure, before the fix", "fc-ieee36", "safety-sac+teacher"),
    ("pure", "fix-ieee36", "safety-sac+teacher"),
    ("pure +forecast", "fix-ieee36", "safety-sac+teacher+forecast"),
    ("pure, one DAgger round", "dagger-ieee36", "safety-sac+teacher"),
    ("shield16", "fix-shield-ieee36", "safety-sac+teacher+shield16"),
    ("shield16 +forecast", "fix-shield-ieee36", "safety-sac+teacher+forecast+shield16"),
]


def main() -> None:
    cache: dict[str, dict] = {}
    values = []
    for label, folder, method in ROWS:
        if folder not in cache:
            cache[folder] = json.loads(Path("experiments", folder, "results.json").read_text())
        row = cache[folder][method]
        values.append((label, row["mean"], row["std"]))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    panels = (("survival_steps", "survival (of 864)"), ("safety_cost", "SafetyCost"))
    for ax, (key, title) in zip(axes, panels, strict=True):
        ax.barh(
            [v[0] for v in values],
            [v[1][key] for v in values],
            xerr=[v[2][key] for v in values],
            color=["#888", "#444", "#c84", "#c84", "#d96", "#a5c", "#48c", "#69d"],
            capsize=3,
        )
        ax.invert_yaxis()
        ax.set_title(f"ieee36 held out, 9 episodes x 3 seeds: {title}")
        if key == "survival_steps":
            ax.set_xlim(700, 870)
            ax.axvline(841.3, color="k", linestyle=":", linewidth=1)
            ax.text(842, 7.4, "bar 841.3", fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "maskfix.png", dpi=110)
    print(f"saved {HERE / 'maskfix.png'}")


if __name__ == "__main__":
    main()
