"""Held-out survival per run-episode of the pure policy (the gate margin each compare chose), before
and after safe mode's revert is checked against keep (the same runs, episodes and command), beside
doing nothing and greedy (after), one panel per part of run.sh that has finished.

    python docs/results/revert-check/plot.py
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
# part of run.sh -> the same runs played on the code before (safe mode's reconnection checked, its
# revert not; for ours on ieee36 neither)
BEFORE = {
    "neurips-1e-3": X / "reconnect-check/neurips-1e-3",
    "neurips-3e-4": X / "reconnect-check/neurips-3e-4",
    "ours-neurips": X / "loading-ours/ieee36-neurips",
    "ieee118-1e-3": X / "reconnect-check/ieee118-1e-3",
    "ieee118-3e-4": X / "reconnect-check/ieee118-3e-4",
    "ours-ieee118-3e-4": X / "loading-ours/ieee118",
    "ours-ieee118-1e-3": X / "loading-ours/ieee118-1e-3",
    "ieee36-1e-3": X / "reconnect-check/ieee36-1e-3",
    "ieee36-3e-4": X / "loading-ieee36/compare",  # not run: stopped for the session's time
    "ours-ieee36": X / "loading-ours/ieee36",  # the code before both checks (run-ieee36.sh stopped)
}


def results(compare: Path) -> dict:
    return json.loads((compare / "results.json").read_text())


def survival(rows: dict, key: str) -> list[int]:
    return [e["survival_steps"] for e in rows[key]["episodes"]]


def main() -> None:
    done = {
        part: src
        for part, src in BEFORE.items()
        if (X / "revert-check" / part / "results.json").exists() and (src / "results.json").exists()
    }
    fig, axes = plt.subplots(len(done), 1, figsize=(14, 3.6 * len(done)), squeeze=False)
    for ax, (part, source) in zip(axes[:, 0], done.items(), strict=True):
        after_rows, before_rows = results(X / "revert-check" / part), results(source)
        row = next(k for k in after_rows if k.endswith("+chosen"))
        before, after = survival(before_rows, row), survival(after_rows, row)
        episodes = len(survival(after_rows, "do-nothing"))
        x = np.arange(len(after))
        ax.bar(x - 0.2, before, 0.4, color="#bbbbbb", label=f"revert unchecked (mean {np.mean(before):.1f})")
        ax.bar(
            x + 0.2, after, 0.4, color="#1f77b4", label=f"checked against keep (mean {np.mean(after):.1f})"
        )
        for name, style in (("do-nothing", "k_"), ("greedy", "g_")):
            ref = survival(after_rows, name)
            ax.plot(
                x, [ref[i % episodes] for i in x], style, markersize=14, label=f"{name} ({np.mean(ref):.1f})"
            )
        ax.set_xticks(x, [f"s{i // episodes} e{i % episodes}" for i in x], fontsize=7)
        ax.set_ylabel("survival (steps)")
        ax.set_title(
            f"{part} ({row.removesuffix('+chosen')}): the pure policy held out, per run (s) and episode (e)"
        )
        ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    fig.tight_layout()
    fig.savefig(HERE / "episodes.png", dpi=110)
    print(f"saved {HERE / 'episodes.png'}")


if __name__ == "__main__":
    main()
