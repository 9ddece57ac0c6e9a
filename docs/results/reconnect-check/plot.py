"""Held-out survival per run-episode of the pure policy (the gate margin each compare chose), before
and after safe mode's reconnection is checked (the same runs, episodes and command), beside doing
nothing and greedy, one panel per part of run.sh that has finished.

    python docs/results/reconnect-check/plot.py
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
ROW = "safety-sac+teacher+loading+chosen"
# part of run.sh -> the source compare its runs were copied from (the code before the check)
PARTS = {
    "ieee118-1e-3": X / "loading-lr-ieee118/compare",
    "ieee118-3e-4": X / "loading-ieee118/compare",
    "neurips-1e-3": X / "loading-lr-neurips/compare",
    "neurips-3e-4": X / "loading-neurips/compare",
}


def survival(compare: Path, key: str) -> list[int]:
    return [e["survival_steps"] for e in json.loads((compare / "results.json").read_text())[key]["episodes"]]


def main() -> None:
    done = {
        part: src for part, src in PARTS.items() if (X / "reconnect-check" / part / "results.json").exists()
    }
    fig, axes = plt.subplots(len(done), 1, figsize=(14, 3.6 * len(done)), squeeze=False)
    for ax, (part, source) in zip(axes[:, 0], done.items(), strict=True):
        checked = X / "reconnect-check" / part
        before, after = survival(source, ROW), survival(checked, ROW)
        episodes = len(survival(checked, "do-nothing"))
        x = np.arange(len(after))
        ax.bar(x - 0.2, before, 0.4, color="#bbbbbb", label=f"unchecked (mean {np.mean(before):.1f})")
        ax.bar(x + 0.2, after, 0.4, color="#1f77b4", label=f"checked (mean {np.mean(after):.1f})")
        for name, style in (("do-nothing", "k_"), ("greedy", "g_")):
            row = survival(checked, name)
            ax.plot(
                x, [row[i % episodes] for i in x], style, markersize=14, label=f"{name} ({np.mean(row):.1f})"
            )
        ax.set_xticks(x, [f"s{i // episodes} e{i % episodes}" for i in x], fontsize=7)
        ax.set_ylabel("survival (steps)")
        ax.set_title(f"{part}: the pure policy held out, per run (s) and episode (e)")
        ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    fig.tight_layout()
    fig.savefig(HERE / "episodes.png", dpi=110)
    print(f"saved {HERE / 'episodes.png'}")


if __name__ == "__main__":
    main()
