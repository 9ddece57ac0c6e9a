"""Held-out survival per episode on ieee36-neurips with and without the DAgger round, beside doing
nothing, reconnect and greedy: the pure policy (each recipe's runs at the gate margin their training
episodes chose) and the shield (K = 16), per training seed and their mean.

    python docs/results/dagger-loading-neurips/plot.py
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
RECIPES = {  # label: the compare's results.json
    "160 expert episodes (the recipe)": X / "teacher-size-neurips/buffer/results.json",
    "+ 80 DAgger episodes": X / "dagger-loading-neurips/compare/results.json",
}
ROWS = {
    "pure (chosen margin)": "safety-sac+teacher+loading+chosen",
    "shielded K = 16": "safety-sac+teacher+loading+shield16",
}


def compare_row(path: Path, key: str) -> np.ndarray:
    """(seeds, episodes) survival of one compare row."""
    steps = [e["survival_steps"] for e in json.loads(path.read_text())[key]["episodes"]]
    return np.asarray(steps).reshape(-1, 9)


def main() -> None:
    first = next(iter(RECIPES.values()))
    references = {n: compare_row(first, n)[0] for n in ("do-nothing", "reconnect", "greedy")}
    fig, axes = plt.subplots(1, len(ROWS), figsize=(7.5 * len(ROWS), 4.4), squeeze=False)
    episodes = np.arange(9)
    for ax, (title, key) in zip(axes[0], ROWS.items(), strict=True):
        for name, style in (("do-nothing", "k:"), ("reconnect", "c--"), ("greedy", "g-")):
            ax.plot(episodes, references[name], style, label=f"{name} ({references[name].mean():.1f})")
        for (name, path), colour, shift in zip(
            RECIPES.items(), ("tab:blue", "tab:red"), (-0.1, 0.1), strict=True
        ):
            survival = compare_row(path, key)
            ax.plot(episodes + shift, survival.T, "o", color=colour, alpha=0.5, ms=4)
            ax.plot(
                episodes + shift, survival.mean(0), "-", color=colour, label=f"{name}: {survival.mean():.1f}"
            )
        ax.set(
            title=f"ieee36-neurips held out: {title}", xlabel="held-out episode", ylabel="survival (of 864)"
        )
        ax.set_xticks(episodes)
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    out = HERE / "episodes.png"
    fig.savefig(out, dpi=110)
    print(f"saved {out}")


if __name__ == "__main__":
    main()
