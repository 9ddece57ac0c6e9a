"""The direct look-ahead's figure: decision time in danger of the fast greedy and of the shield on the
three grids -- each candidate through grid2op's step, through ForecastGrid's first round (43edff9,
``run.sh``) and its second (keep simulated once, the cascade and game over answered directly,
``run-2.sh``), and the third (``run-3.sh``: the bench's warm, interleaved protocol) -- beside the
issue's 1/20 of the exhaustive greedy measured in the same process (README).
Each round's bars come from its own bench (one process each, so each round's bars are comparable with
each other and with its own 1/20 line).  Run from the repository root:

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
ROUNDS = (
    ("first round (43edff9)", "step_costs_{grid}.json"),
    ("second round (4aa69e5-a40e659)", "round-2/step_costs_{grid}.json"),
    (
        "third round: warm, interleaved (80fcaba; ieee118 not benched)",
        "round-3/step_costs_{grid}_repeats-3.json",
    ),
)
BARS = (  # label, row of the bench, colour
    ("fast greedy, grid2op's step", "greedy, grid2op's step per candidate, decision (in danger)", "#e90"),
    ("fast greedy, ForecastGrid", "greedy decision (in danger)", "#3a7"),
    ("shield K=16, grid2op's step", f"{SHIELD}, grid2op's step per candidate, decision (in danger)", "#fc8"),
    ("shield K=16, ForecastGrid", f"{SHIELD} decision (in danger)", "#2a5a9a"),
)


def main() -> None:
    fig, axes = plt.subplots(1, len(ROUNDS), figsize=(18, 4.8), sharey=True)
    width = 0.2
    for ax, (title, pattern) in zip(axes, ROUNDS, strict=True):
        for g, grid in enumerate(GRIDS):
            if not (HERE / pattern.format(grid=grid)).exists():
                continue  # a round that did not bench this grid
            bench = json.loads((HERE / pattern.format(grid=grid)).read_text())
            rows = {r["what"]: r["ms"] for r in bench["rows"]}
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
                label="1/20 of the exhaustive greedy (same process)" if g == 0 else None,
            )
        ax.set_xticks(np.arange(len(GRIDS)), GRIDS)
        ax.set_title(title, fontsize=10)
    axes[0].set_ylabel("ms per decision on danger states")
    axes[0].legend(fontsize=8, loc="upper left")
    fig.suptitle(
        "decision time in danger, one process per grid and round (scripts/bench_step.py, 2 shared cores)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(HERE / "decision-times.png", dpi=120, bbox_inches="tight")
    print(f"saved {HERE / 'decision-times.png'}")


if __name__ == "__main__":
    main()
