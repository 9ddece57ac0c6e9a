"""Table and chart for docs/results/reserve-neurips/ (run from the repository root after reserve.sh):
the shield's reserve size on ieee36-neurips's first 63 training episodes.

    python docs/results/reserve-neurips/summarise.py > docs/results/reserve-neurips/tables-summary.md
"""

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

C = Path("experiments/shield-choice/neurips-train63")
X = Path("experiments/reserve-neurips/train63")
OUT = Path("docs/results/reserve-neurips")
FOLDERS = {0: X / "shield16-unsafe0", 32: X / "shield16-unsafe32", 128: C / "shield16-0.95-loading"}


def per_run(folder: Path, key: str) -> list[float]:
    blocks = json.loads((folder / "results.json").read_text())["results"].values()
    return [b["mean"][key] for b in blocks]


def main() -> None:
    refs = {a: per_run(C / a, "survival_steps")[0] for a in ("do-nothing", "greedy")}
    cost_refs = {a: per_run(C / a, "safety_cost")[0] for a in ("do-nothing", "greedy")}
    print("| shield_unsafe (the reserve) | survival (per run) | SafetyCost |")
    print("|---|---|---|")
    for a in refs:
        print(f"| {a} | {refs[a]:.1f} | {cost_refs[a]:.3f} |")
    rows = {}
    for reserve, folder in FOLDERS.items():
        survival, cost = per_run(folder, "survival_steps"), per_run(folder, "safety_cost")
        rows[reserve] = (survival, cost)
        runs = ", ".join(f"{v:.1f}" for v in survival)
        print(
            f"| {reserve} | {np.mean(survival):.1f} ± {np.std(survival):.1f} ({runs}) | "
            f"{np.mean(cost):.3f} ± {np.std(cost):.3f} |"
        )
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for ax, index, title, lines in (
        (axes[0], 0, "survival (steps)", refs),
        (axes[1], 1, "SafetyCost (lower is safer)", cost_refs),
    ):
        sizes = list(rows)
        means = [np.mean(rows[s][index]) for s in sizes]
        stds = [np.std(rows[s][index]) for s in sizes]
        ax.errorbar([str(s) for s in sizes], means, yerr=stds, fmt="o-", color="#3b7dd8", capsize=4)
        ax.axhline(lines["greedy"], color="#d62728", ls="--", lw=1, label=f"greedy {lines['greedy']:.3g}")
        ax.set_xlabel("shield_unsafe (the reserve)")
        ax.set_title(f"ieee36-neurips, 63 training episodes: {title}", fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "reserve-neurips.png", dpi=120)
    print(f"\nsaved {OUT / 'reserve-neurips.png'}")


if __name__ == "__main__":
    main()
