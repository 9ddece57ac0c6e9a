"""The loading critic's held-out episodes on both grids, one panel each: survival per episode of
doing nothing, reconnect, greedy, and the three seeds of safety-sac+teacher+loading pure and
shielded (K = 16), from the two compares of run.sh and ../loading-ieee36/run.sh.

    python docs/results/loading-neurips/plot.py
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

HERE = Path(__file__).parent
ROOT = HERE.parents[2]
PANELS = (
    ("ieee36-neurips", ROOT / "experiments/loading-neurips/compare/results.json"),
    ("ieee36", ROOT / "experiments/loading-ieee36/compare/results.json"),
)
METHOD = "safety-sac+teacher+loading"


def main() -> None:
    fig, axes = plt.subplots(1, len(PANELS), figsize=(15, 4.4))
    for ax, (grid, path) in zip(axes, PANELS, strict=True):
        results = json.loads(path.read_text())
        references = {
            name: [e["survival_steps"] for e in results[name]["episodes"]]
            for name in ("do-nothing", "reconnect", "greedy")
        }
        n = len(references["do-nothing"])
        x = np.arange(n)
        for name, style in (("do-nothing", "k-"), ("reconnect", "c:"), ("greedy", "g--")):
            ax.plot(x, references[name], style, lw=1.5, label=name)
        for key, colour, label in (
            (METHOD, "tab:red", "pure (K = 0)"),
            (f"{METHOD}+shield16", "tab:blue", "shielded (K = 16)"),
        ):
            runs = np.array([e["survival_steps"] for e in results[key]["episodes"]]).reshape(-1, n)
            for seed, row in enumerate(runs):
                ax.scatter(x + (seed - 1) * 0.12, row, s=18, color=colour, label=label if seed == 0 else None)
        ax.set_title(f"{grid}: {METHOD}, 3 seeds, held out")
        ax.set_xlabel("held-out episode")
        ax.set_ylabel("survival (grid steps)")
        ax.set_xticks(x)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "episodes.png", dpi=110)
    print(f"wrote {HERE / 'episodes.png'}")


if __name__ == "__main__":
    main()
