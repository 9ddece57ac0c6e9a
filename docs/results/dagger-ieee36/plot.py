"""Held-out survival and SafetyCost of the expert-data and aggregated-DAgger runs beside the references
(repository root):

    python docs/results/dagger-ieee36/plot.py

Reads the compares' ``results.json`` under experiments/dagger-ieee36 (run.sh, shield.sh); writes
``dagger.png`` beside this script.  Error bars: over seeds for the runs, over episodes for the references.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).parent
ROOT = Path("experiments/dagger-ieee36")
ROWS = [  # (label, compare folder, method, colour)
    ("do-nothing", "expert", "do-nothing", "#888"),
    ("greedy", "expert", "greedy", "#444"),
    ("pure, expert data", "expert", "safety-sac+teacher", "#c84"),
    ("pure, DAgger D0+D1", "aggregated", "safety-sac+teacher", "#a5c"),
    ("pure, DAgger D0+D1+D2", "aggregated2", "safety-sac+teacher", "#c8e"),
    ("shield16, expert data", "expert-shield", "safety-sac+teacher+shield16", "#48c"),
    ("shield16, DAgger D0+D1", "aggregated-shield", "safety-sac+teacher+shield16", "#69d"),
    ("shield16, DAgger D0+D1+D2", "aggregated2-shield", "safety-sac+teacher+shield16", "#9be"),
]


def main() -> None:
    rows = []
    for label, folder, method, colour in ROWS:
        path = ROOT / folder / "results.json"
        if path.exists():  # round2.sh / shield.sh may not have run yet
            result = json.loads(path.read_text())[method]
            rows.append((label, result["mean"], result["std"], colour))
    fig, axes = plt.subplots(1, 2, figsize=(12, 3.6))
    panels = (("survival_steps", "survival (of 864)"), ("safety_cost", "SafetyCost"))
    for ax, (key, title) in zip(axes, panels, strict=True):
        ax.barh(
            [r[0] for r in rows],
            [r[1][key] for r in rows],
            xerr=[r[2][key] for r in rows],
            color=[r[3] for r in rows],
            capsize=3,
        )
        ax.invert_yaxis()
        ax.set_title(f"ieee36 held out, 9 episodes x 3 seeds: {title}")
        if key == "survival_steps":
            ax.set_xlim(700, 870)
            ax.axvline(841.3, color="k", linestyle=":", linewidth=1)
            ax.text(842, len(rows) - 0.6, "bar 841.3", fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "dagger.png", dpi=110)
    print(f"saved {HERE / 'dagger.png'}")


if __name__ == "__main__":
    main()
