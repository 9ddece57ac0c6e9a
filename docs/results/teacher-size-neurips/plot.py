"""Held-out survival per episode with 40 and 160 teacher episodes, beside doing nothing, reconnect and
greedy: the runs (safety-sac+teacher+loading, each at the gate margin its training episodes chose; the
40-episode runs as ../reconnect-check/ played them on today's code; run-buffer.sh's with the buffer
that holds every teacher decision) and the prototype critics fitted
without RL (each size at the margin its training episodes chose).

    python docs/results/teacher-size-neurips/plot.py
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
MARGINS = ("0.0", "0.02", "0.05", "0.1")


def compare_row(path: Path, key: str) -> np.ndarray:
    """(seeds, episodes) survival of one compare row."""
    steps = [e["survival_steps"] for e in json.loads(path.read_text())[key]["episodes"]]
    return np.asarray(steps).reshape(-1, 9)


def prototype(size: str) -> tuple[np.ndarray, str, float]:
    """The held-out survival (critics, episodes) at the margin the training episodes chose, the margin,
    and its mean survival there (the highest mean over the three critics; a tie keeps the first)."""
    folder = X / "teacher-size-neurips/prototype"
    train = json.loads((folder / f"choice-train-{size}.json").read_text())["results"]
    held = json.loads((folder / f"held-out-{size}.json").read_text())["results"]

    def rows(results: dict, margin: str) -> np.ndarray:
        return np.asarray([v["survival"] for k, v in results.items() if k.endswith(f" margin {margin}")])

    best = max(MARGINS, key=lambda m: (rows(train, m).mean(), -MARGINS.index(m)))
    return rows(held, best), best, float(rows(train, best).mean())


def main() -> None:
    runs = X / "teacher-size-neurips/compare/results.json"
    references = {n: compare_row(runs, n)[0] for n in ("do-nothing", "reconnect", "greedy")}
    panels = [
        (
            "the runs (RL, the critic a head)",
            {
                "40 episodes": compare_row(X / "reconnect-check/neurips-1e-3/results.json", ROW),
                "160 episodes": compare_row(runs, ROW),
                "160 episodes, buffer 9,255 (chosen)": compare_row(
                    X / "teacher-size-neurips/buffer/results.json", ROW
                ),
            },
        )
    ]
    if (X / "teacher-size-neurips/prototype/held-out-40.json").exists():
        sizes = {}
        for size in ("40", "160"):
            survival, margin, train = prototype(size)
            sizes[f"{size} episodes (margin {margin}; training {train:.1f})"] = survival
        panels.append(("the prototype (the critic alone, no RL)", sizes))
    fig, axes = plt.subplots(1, len(panels), figsize=(7.5 * len(panels), 4.4), squeeze=False)
    episodes = np.arange(9)
    for ax, (title, rows) in zip(axes[0], panels, strict=True):
        for name, style in (("do-nothing", "k:"), ("reconnect", "c--"), ("greedy", "g-")):
            ax.plot(episodes, references[name], style, label=f"{name} ({references[name].mean():.1f})")
        colours = ("tab:blue", "tab:red", "tab:purple")[: len(rows)]
        styles = zip(rows.items(), colours, (-0.15, 0.0, 0.15)[: len(rows)], strict=True)
        for (name, survival), colour, shift in styles:
            ax.plot(episodes + shift, survival.T, "o", color=colour, alpha=0.5, ms=4)
            label = f"{name}: {survival.mean():.1f}"
            ax.plot(episodes + shift, survival.mean(0), "-", color=colour, label=label)
        ax.set(title=f"ieee36-neurips held out: {title}", xlabel="held-out episode")
        ax.set_ylabel("survival (of 864)")
        ax.set_xticks(episodes)
        ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    out = HERE / "episodes.png"
    fig.savefig(out, dpi=110)
    print(f"saved {out}")


if __name__ == "__main__":
    main()
