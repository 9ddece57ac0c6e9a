"""Held-out survival per episode of the pure policy with the loading critic at both learning rates,
each at the gate margin its training episodes chose, beside doing nothing, reconnect and greedy (one
panel per grid; from run.sh's, run-neurips.sh's, held.sh's and ../loading-*'s compares).

    python docs/results/loading-lr/plot.py
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

HERE = Path(__file__).parent
X = HERE.parents[2] / "experiments"
METHOD = "safety-sac+teacher+loading"


def compare_row(path: Path, key: str) -> list[int]:
    return [e["survival_steps"] for e in json.loads(path.read_text())[key]["episodes"]]


def evaluated(folder: Path) -> list[int]:
    """Seeds 0-2 of ``magrid evaluate --out`` folders (held.sh), one after the other."""
    rows = []
    for seed in range(3):
        results = json.loads((folder / f"seed-{seed}" / "results.json").read_text())["results"]
        rows += [e["survival_steps"] for e in next(iter(results.values()))["episodes"]]
    return rows


PANELS = (
    (
        "ieee36-neurips",
        X / "loading-lr-neurips/compare/results.json",
        lambda: compare_row(X / "loading-lr-neurips/compare/results.json", f"{METHOD}+chosen"),
        "margin 0.05",
        lambda: compare_row(X / "loading-neurips/compare/results.json", f"{METHOD}+chosen"),
        "margin 0",
    ),
    (
        "ieee36",
        X / "loading-lr-ieee36/compare/results.json",
        lambda: compare_row(X / "loading-lr-ieee36/compare/results.json", f"{METHOD}+chosen"),
        "margin 0.05",
        lambda: evaluated(X / "loading-lr-ieee36/held-3e-4"),
        "margin 0.1",
    ),
)


def main() -> None:
    fig, axes = plt.subplots(1, len(PANELS), figsize=(15, 4.4))
    for ax, (grid, compare, fast, fast_margin, slow, slow_margin) in zip(axes, PANELS, strict=True):
        references = {n: compare_row(compare, n) for n in ("do-nothing", "reconnect", "greedy")}
        n = len(references["do-nothing"])
        x = np.arange(n)
        for name, style in (("do-nothing", "k-"), ("reconnect", "c:"), ("greedy", "g--")):
            ax.plot(x, references[name], style, lw=1.5, label=name)
        for rows, colour, label, shift in (
            (fast(), "tab:red", f"lr_loading 1e-3, {fast_margin} (the protocol's row)", 0.0),
            (slow(), "tab:grey", f"3e-4, {slow_margin}", 0.4),
        ):
            runs = np.array(rows).reshape(-1, n)
            for seed, row in enumerate(runs):
                offset = shift + (seed - 1) * 0.1
                ax.scatter(x + offset, row, s=18, color=colour, label=label if seed == 0 else None)
        ax.set_title(f"{grid}: pure policy, margin chosen on training episodes, 3 seeds, held out")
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
