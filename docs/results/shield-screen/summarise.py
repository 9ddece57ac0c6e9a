"""Tables and a chart for docs/results/shield-screen/ (run from the repository root after screen.sh):
the DC screen's share of the shield's K, on the training episodes that choose and held out.

    python docs/results/shield-screen/summarise.py > docs/results/shield-screen/tables-summary.md
"""

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

C = Path("experiments/shield-choice")  # the share 8: ../shield-choice/'s evaluations
X = Path("experiments/shield-screen")
OUT = Path("docs/results/shield-screen")
SHARES = (0, 8, 16)
GRIDS = {  # grid: (training references, training folder per share, held-out folder per share)
    "ieee36": (
        C / "ieee36-aug45",
        {
            0: X / "ieee36-aug45/shield16-screen0",
            8: C / "ieee36-aug45/shield16-0.95-safety",
            16: X / "ieee36-aug45/shield16-screen16",
        },
        {0: X / "ieee36-held-screen0", 8: C / "ieee36-held-0.95-safety", 16: X / "ieee36-held-screen16"},
    ),
    "ieee36-neurips": (
        C / "neurips-train63",
        {
            0: X / "neurips-train63/shield16-screen0",
            8: C / "neurips-train63/shield16-0.95-loading",
            16: X / "neurips-train63/shield16-screen16",
        },
        {0: X / "neurips-held-screen0", 8: C / "neurips-held-0.95-loading", 16: X / "neurips-held-screen16"},
    ),
}
KEYS = ("survival_steps", "safety_cost", "decision_ms_danger")
METHOD = "safety-sac+teacher+shield16"


def per_run(folder: Path) -> dict[str, list[float]]:
    """A training-episode evaluation: each run's (or the reference's) mean of every key."""
    blocks = json.loads((folder / "results.json").read_text())["results"].values()
    return {k: [b["mean"][k] for b in blocks] for k in KEYS}


def held_out(folder: Path) -> dict[str, dict[str, tuple[float, float]]]:
    """A compare: per agent, (mean, std) of every key (over seeds; references over episodes)."""
    results = json.loads((folder / "results.json").read_text())
    return {
        a: {k: (r["mean"][k], r["std"][k]) for k in KEYS} for a, r in results.items() if a != "provenance"
    }


def main() -> None:
    fig, axes = plt.subplots(len(GRIDS), 2, figsize=(10, 3.4 * len(GRIDS)), squeeze=False)
    for row, (grid, (refs_folder, train, held)) in enumerate(GRIDS.items()):
        refs = {a: per_run(refs_folder / a) for a in ("do-nothing", "greedy")}
        print(f"### {grid}: training episodes (mean ± std over the 3 runs)\n")
        print("| DC screen's share of K = 16 | survival | SafetyCost | decision ms, danger steps |")
        print("|---|---|---|---|")
        for a, r in refs.items():
            print(f"| {a} | {r['survival_steps'][0]:.1f} | {r['safety_cost'][0]:.3f} | - |")
        runs = {s: per_run(train[s]) for s in SHARES}
        for s, r in runs.items():
            cells = " | ".join(
                f"{np.mean(r[k]):.{d}f} ± {np.std(r[k]):.{d}f}" for k, d in zip(KEYS, (1, 3, 1), strict=True)
            )
            print(f"| {s} | {cells} |")
        chosen = max(
            SHARES, key=lambda s: (np.mean(runs[s]["survival_steps"]), -np.mean(runs[s]["safety_cost"]))
        )
        print(f"\nchosen on the training episodes: {chosen}\n")
        print(f"### {grid}: held out (mean ± std over seeds; references over episodes)\n")
        print("| DC screen's share of K = 16 | survival | SafetyCost | decision ms, danger steps |")
        print("|---|---|---|---|")
        results = {s: held_out(held[s]) for s in SHARES}
        first = results[SHARES[0]]
        for a in ("do-nothing", "greedy"):
            print(f"| {a} | {first[a]['survival_steps'][0]:.1f} | {first[a]['safety_cost'][0]:.3f} | - |")
        for s, r in results.items():
            cells = " | ".join(
                f"{r[METHOD][k][0]:.{d}f} ± {r[METHOD][k][1]:.{d}f}"
                for k, d in zip(KEYS, (1, 3, 1), strict=True)
            )
            print(f"| {s}{' (chosen)' if s == chosen else ''} | {cells} |")
        print()
        panels = (
            (
                "training episodes",
                {
                    s: (np.mean(r["survival_steps"]), np.std(r["survival_steps"]), np.mean(r["safety_cost"]))
                    for s, r in runs.items()
                },
                {a: r["survival_steps"][0] for a, r in refs.items()},
            ),
            (
                "held out",
                {s: (*r[METHOD]["survival_steps"], r[METHOD]["safety_cost"][0]) for s, r in results.items()},
                {a: first[a]["survival_steps"][0] for a in ("do-nothing", "greedy")},
            ),
        )
        for col, (title, bars, lines) in enumerate(panels):
            ax = axes[row][col]
            greedy = lines["greedy"]
            gaps = [b[0] - greedy for b in bars.values()]
            labels = [f"{s}{' *' if s == chosen else ''}" for s in bars]
            ax.errorbar(labels, gaps, yerr=[b[1] for b in bars.values()], fmt="o", color="#3b7dd8", capsize=4)
            for i, (gap, b) in enumerate(zip(gaps, bars.values(), strict=True)):
                ax.annotate(
                    f"{b[0]:.1f}\nSafetyCost {b[2]:.3f}",
                    (i, gap),
                    ha="left",
                    va="center",
                    fontsize=8,
                    xytext=(8, 0),
                    textcoords="offset points",
                )
            ax.axhline(0, color="#d62728", lw=1, ls="--")
            ax.set_xlim(-0.5, len(labels) - 0.2)
            span = max(abs(g) for g in gaps) + 5
            ax.set_ylim(-1.3 * span, 1.3 * span)
            ax.set_xlabel("DC screen's share of K = 16 (* chosen on training episodes)")
            ax.set_ylabel("survival - greedy's (steps)")
            ax.set_title(
                f"{grid}, {title}: greedy {greedy:.1f}, do-nothing {lines['do-nothing']:.1f}", fontsize=10
            )
    fig.tight_layout()
    fig.savefig(OUT / "shield-screen.png", dpi=120)
    print(f"saved {OUT / 'shield-screen.png'}")


if __name__ == "__main__":
    main()
