"""The direct look-ahead's figure: decision time in danger of the fast greedy and of the shield, each
with every candidate through grid2op's step and with ForecastGrid, on the three grids, beside the
issue's 1/20 of the exhaustive greedy (README).  Reads the benches' JSON (run.sh); run from the
repository root:

    python docs/results/direct-lookahead/plot.py
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

HERE = Path(__file__).parent
GRIDS = ("ieee36", "ieee36-neurips", "ieee118")
SHIELD = "safety-sac+teacher/seed-0 (K=16)"
BARS = (  # label, row of the bench, colour
    ("fast greedy, grid2op's step", "greedy, grid2op's step per candidate, decision (in danger)", "#e90"),
    ("fast greedy, ForecastGrid", "greedy decision (in danger)", "#3a7"),
    ("shield K=16, grid2op's step", f"{SHIELD}, grid2op's step per candidate, decision (in danger)", "#fc8"),
    ("shield K=16, ForecastGrid", f"{SHIELD} decision (in danger)", "#2a5a9a"),
)


def main() -> None:
    fig, ax = plt.subplots(figsize=(9, 4.6))
    width = 0.2
    for g, grid in enumerate(GRIDS):
        rows = {
            r["what"]: r["ms"] for r in json.loads((HERE / f"step_costs_{grid}.json").read_text())["rows"]
        }
        for b, (label, row, colour) in enumerate(BARS):
            x = g + (b - 1.5) * width
            ax.bar(x, rows[row], width, color=colour, label=label if g == 0 else None)
            ax.text(x, rows[row], f"{rows[row]:.0f}", ha="center", va="bottom", fontsize=7)
        twentieth = rows["greedy-exhaustive decision (in danger)"] / 20
        ax.hlines(
            twentieth,
            g - 2 * width,
            g + 2 * width,
            colors="black",
            linestyles="--",
            label="1/20 of the exhaustive greedy" if g == 0 else None,
        )
    ax.set_xticks(np.arange(len(GRIDS)), GRIDS)
    ax.set_ylabel("ms per decision on danger states")
    ax.set_title(
        "decision time in danger, one process per grid (scripts/bench_step.py, 2 shared cores)", fontsize=9
    )
    ax.legend(fontsize=8, ncol=2, loc="upper left")
    fig.tight_layout()
    fig.savefig(HERE / "decision-times.png", dpi=120, bbox_inches="tight")
    print(f"saved {HERE / 'decision-times.png'}")


if __name__ == "__main__":
    main()
