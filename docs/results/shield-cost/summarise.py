"""Tables and a chart for docs/results/shield-cost/ (run from the repository root after cost.sh and
relaxed.sh): the safety cost a shielded candidate must not raise, the paper's C, the SafetyCost
metric's share of the step, or the paper's C relaxed to the metric's where it leaves every candidate
overloaded, on the training episodes that choose and held out.

    python docs/results/shield-cost/summarise.py > docs/results/shield-cost/tables-summary.md
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

C = Path("experiments/shield-choice")
OURS = Path("experiments/ours-neurips")
X = Path("experiments/shield-cost")
OUT = Path("docs/results/shield-cost")
COSTS = ("paper", "metric", "paper-then-metric")
# (grid, method): training references, training folder per cost, held-out folder per cost; the paper side
# is the evaluation that chose the other settings (../shield-choice/, ../ours-neurips/)
CASES = {
    ("ieee36-neurips", "safety-sac+teacher"): (
        C / "neurips-train63",
        {
            "paper": C / "neurips-train63/shield16-0.95-loading",
            "metric": X / "neurips-train63/safety-metric",
            "paper-then-metric": X / "neurips-train63/safety-paper-then-metric",
        },
        {
            "paper": C / "neurips-held-0.95-loading",
            "metric": X / "neurips-held-safety-metric",
            "paper-then-metric": X / "neurips-held-safety-paper-then-metric",
        },
    ),
    ("ieee36-neurips", "ours+teacher"): (
        OURS / "train63",
        {
            "paper": OURS / "train63/shield16-0.95",
            "metric": X / "neurips-train63/ours-metric",
            "paper-then-metric": X / "neurips-train63/ours-paper-then-metric",
        },
        {
            "paper": OURS / "held-0.95-screen8",
            "metric": X / "neurips-held-ours-metric",
            "paper-then-metric": X / "neurips-held-ours-paper-then-metric",
        },
    ),
    ("ieee36", "safety-sac+teacher"): (
        C / "ieee36-aug45",
        {
            "paper": C / "ieee36-aug45/shield16-0.95-safety",
            "metric": X / "ieee36-aug45/safety-metric",
            "paper-then-metric": X / "ieee36-aug45/safety-paper-then-metric",
        },
        {
            "paper": C / "ieee36-held-0.95-safety",
            "metric": X / "ieee36-held-safety-metric",
            "paper-then-metric": X / "ieee36-held-safety-paper-then-metric",
        },
    ),
    ("ieee36", "ours+teacher"): (
        C / "ours-ieee36-aug45",
        {
            "paper": C / "ours-ieee36-aug45/shield16-0.95-loading",
            "metric": X / "ieee36-aug45/ours-metric",
            "paper-then-metric": X / "ieee36-aug45/ours-paper-then-metric",
        },
        {
            "paper": C / "ours-ieee36-held-0.95-loading",
            "metric": X / "ieee36-held-ours-metric",
            "paper-then-metric": X / "ieee36-held-ours-paper-then-metric",
        },
    ),
}
KEYS = ("survival_steps", "safety_cost", "overload_rate", "voltage_violation_rate", "decision_ms_danger")
DIGITS = (1, 3, 2, 2, 1)
HEADER = (
    "| {} | survival | SafetyCost | overload % | voltage % | decision ms, danger steps |\n"
    "|---|---|---|---|---|---|"
)


def per_run(folder: Path) -> dict[str, list[float]]:
    """A training-episode evaluation: each run's (or the reference's) mean of every key."""
    blocks = json.loads((folder / "results.json").read_text())["results"].values()
    return {k: [b["mean"][k] for b in blocks] for k in KEYS}


def held_out(folder: Path) -> dict:
    """A compare's results.json: per agent, mean, std (over seeds; references over episodes), episodes."""
    results = json.loads((folder / "results.json").read_text())
    return {a: r for a, r in results.items() if a != "provenance"}


def cells(means: dict[str, float], stds: dict[str, float] | None) -> str:
    if stds is None:
        return " | ".join(f"{means[k]:.{d}f}" for k, d in zip(KEYS, DIGITS, strict=True))
    return " | ".join(f"{means[k]:.{d}f} ± {stds[k]:.{d}f}" for k, d in zip(KEYS, DIGITS, strict=True))


def survival_by_episode(result: dict, per_seed: int) -> list[list[int]]:
    """Survival per seed (a row) and held-out episode of a compare's agent: its ``episodes`` are the
    seeds' in turn, ``per_seed`` each (one row for a reference)."""
    steps = [e["survival_steps"] for e in result["episodes"]]
    return [steps[i : i + per_seed] for i in range(0, len(steps), per_seed)]


def main() -> None:
    labels: list[str] = []
    # per cost, the gaps to the greedy expert measured beside it: training survival, held-out survival,
    # held-out SafetyCost
    gaps: dict[str, tuple[list[float], list[float], list[float]]] = {cost: ([], [], []) for cost in COSTS}
    for (grid, method), (refs_folder, train, held) in CASES.items():
        if not all((f / "results.json").exists() for f in (*train.values(), *held.values())):
            print(f"### {grid}, {method}: not measured (cost.sh or relaxed.sh stopped before it)\n")
            continue
        refs = {a: per_run(refs_folder / a) for a in ("do-nothing", "greedy")}
        print(f"### {grid}, {method}: training episodes (mean ± std over the 3 runs)\n")
        print(HEADER.format("shield_cost"))
        for a, r in refs.items():
            print(f"| {a} | {cells({k: v[0] for k, v in r.items()}, None)} |")
        runs = {cost: per_run(train[cost]) for cost in COSTS}
        for cost, r in runs.items():
            means = {k: float(np.mean(v)) for k, v in r.items()}
            stds = {k: float(np.std(v)) for k, v in r.items()}
            print(f"| {cost} | {cells(means, stds)} |")
        chosen = max(
            COSTS, key=lambda c: (np.mean(runs[c]["survival_steps"]), -np.mean(runs[c]["safety_cost"]))
        )
        print(f"\nchosen on the training episodes: {chosen}\n")
        print(f"### {grid}, {method}: held out (mean ± std over seeds; references over episodes)\n")
        print(HEADER.format("shield_cost"))
        agent = f"{method}+shield16"
        results = {cost: held_out(held[cost]) for cost in COSTS}
        for a in ("do-nothing", "greedy"):
            print(f"| {a} | {cells(results['paper'][a]['mean'], None)} |")
        for cost in COSTS:
            r = results[cost][agent]
            mark = " (chosen)" if cost == chosen else ""
            print(f"| {cost}{mark} | {cells(r['mean'], r['std'])} |")
        print("\nsurvival per held-out episode (one row per seed; the greedy expert's first)\n")
        greedy = [e["survival_steps"] for e in results["paper"]["greedy"]["episodes"]]
        print("| | " + " | ".join(f"ep {i}" for i in range(len(greedy))) + " |")
        print("|---" * (1 + len(greedy)) + "|")
        print("| greedy | " + " | ".join(map(str, greedy)) + " |")
        for cost in COSTS:
            for seed, row in enumerate(survival_by_episode(results[cost][agent], len(greedy))):
                print(f"| {cost} seed {seed} | " + " | ".join(map(str, row)) + " |")
        print()
        labels.append(f"{grid}\n{method.removesuffix('+teacher')}\nchosen: {chosen}")
        greedy_held = results["paper"]["greedy"]["mean"]
        for cost in COSTS:
            mean = results[cost][agent]["mean"]
            gaps[cost][0].append(
                float(np.mean(runs[cost]["survival_steps"])) - refs["greedy"]["survival_steps"][0]
            )
            gaps[cost][1].append(mean["survival_steps"] - greedy_held["survival_steps"])
            gaps[cost][2].append(mean["safety_cost"] - greedy_held["safety_cost"])
    x = np.arange(len(labels))
    titles = (
        "survival - greedy's, training episodes",
        "survival - greedy's, held out",
        "SafetyCost - greedy's, held out (below 0: safer)",
    )
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2))
    for panel, (ax, title) in enumerate(zip(axes, titles, strict=True)):
        for offset, cost in zip((-0.27, 0.0, 0.27), COSTS, strict=True):
            ax.bar(x + offset, gaps[cost][panel], 0.26, label=f"shield_cost {cost}")
        ax.axhline(0.0, color="black", lw=0.8)
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_title(title, fontsize=9)
    axes[2].legend(fontsize=8)
    fig.suptitle(
        "the shield's safety check (K = 16, with the teacher), gaps to the greedy expert", fontsize=10
    )
    fig.tight_layout()
    fig.savefig(OUT / "shield-cost.png", dpi=120)
    print(f"saved {OUT / 'shield-cost.png'}", file=sys.stderr)


if __name__ == "__main__":
    main()
