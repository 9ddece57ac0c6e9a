"""Held-out survival at both budgets and the 50,000-step training curves (run from the repository root).

    python docs/results/budget-ieee36/plot.py experiments/fix-ieee36 experiments/fc50k-fixed-ieee36 \
        [experiments/fix-shield-ieee36 experiments/fc50k-fixed-shield-ieee36]

Reads each compare's ``results.json`` (the evaluation: the pure policies, then optionally the
shielded ones) and the long runs' ``progress.csv`` (training); writes ``budget.png`` and
``budget.md`` beside this script.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

HERE = Path(__file__).parent
METHODS = ("safety-sac+teacher", "safety-sac+teacher+forecast")


def held_out(folder: Path) -> dict:
    return json.loads((folder / "results.json").read_text())


def curve(run: Path) -> tuple[np.ndarray, np.ndarray]:
    """Training episodes' survival (the logged mean of recent episodes) against grid steps.

    One row per step: in experiments/fc50k-fixed-ieee36 a first launch's orphaned workers wrote the
    same (deterministic, row for row identical) runs into the same files (README)."""
    with (run / "progress.csv").open() as handle:
        by_step = {float(r["step"]): r for r in csv.DictReader(handle) if float(r["episodes"]) > 0}
    steps = sorted(by_step)
    return np.array(steps), np.array([float(by_step[k]["Metrics/EpSurvival"]) for k in steps])


def main(short: Path, long: Path, short_shield: Path | None = None, long_shield: Path | None = None) -> None:
    results = {10_000: held_out(short), 50_000: held_out(long)}
    rows = ["do-nothing", "greedy", *METHODS]
    if short_shield is not None and long_shield is not None:
        for budget, folder in ((10_000, short_shield), (50_000, long_shield)):
            results[budget].update({k: v for k, v in held_out(folder).items() if k.endswith("shield16")})
        rows += [f"{m}+shield16" for m in METHODS]
    lines = [
        "| method | 10,000 steps | 50,000 steps | SafetyCost 10k | SafetyCost 50k |",
        "|---|---|---|---|---|",
    ]
    for name in rows:
        cells, costs = [], []
        for budget in results:
            row = results[budget][name]
            cells.append(f"{row['mean']['survival_steps']:.1f} ± {row['std']['survival_steps']:.1f}")
            costs.append(f"{row['mean']['safety_cost']:.3f} ± {row['std']['safety_cost']:.3f}")
        lines.append(f"| {name} | {cells[0]} | {cells[1]} | {costs[0]} | {costs[1]} |")
    (HERE / "budget.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    learned = rows[2:]
    fig, (bars, costs_ax, curves) = plt.subplots(1, 3, figsize=(17, 4.2))
    width = 0.35
    for axis, key, low in ((bars, "survival_steps", 700), (costs_ax, "safety_cost", 0.0)):
        for offset, budget in zip((-width / 2, width / 2), results, strict=True):
            means = [results[budget][m]["mean"][key] for m in learned]
            stds = [results[budget][m]["std"][key] for m in learned]
            axis.bar(
                np.arange(len(learned)) + offset,
                means,
                width,
                yerr=stds,
                capsize=4,
                label=f"{budget:,} steps",
            )
        for name, style in (("do-nothing", "--"), ("greedy", ":")):
            axis.axhline(results[50_000][name]["mean"][key], color="k", linestyle=style, label=name)
        axis.set_xticks(
            range(len(learned)),
            [m.replace("safety-sac", "ssac").replace("+", "\n+") for m in learned],
            fontsize=7,
        )
        axis.set_ylim(bottom=low)
        axis.legend(fontsize=7, loc="lower right")
    bars.set_ylim(top=870)
    bars.set_ylabel("held-out survival (of 864), 9 episodes x 3 seeds")
    costs_ax.set_ylabel("held-out SafetyCost (lower is safer)")
    for method, color in zip(METHODS, ("#c84", "#48c"), strict=True):
        for seed, run in enumerate(sorted((long / "runs" / method).glob("seed-*"))):
            steps, survival = curve(run)
            curves.plot(steps, survival, color=color, alpha=0.8, label=method if seed == 0 else None)
    curves.axvline(10_000, color="k", linestyle="--", linewidth=1)
    curves.text(10_300, 0.04, "10,000 steps", fontsize=8, transform=curves.get_xaxis_transform())
    curves.set_xlabel("grid steps")
    curves.set_ylabel("training episodes' survival (recent mean)")
    curves.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(HERE / "budget.png", dpi=110)
    print(f"saved {HERE / 'budget.png'}")


if __name__ == "__main__":
    main(*(Path(a) for a in sys.argv[1:5]))
