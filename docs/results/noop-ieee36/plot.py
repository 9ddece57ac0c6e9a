"""The no-op ablation's held-out results per seed, as a table and a plot (repository root):

    python docs/results/noop-ieee36/plot.py > docs/results/noop-ieee36/per-seed.md

Reads ``results.json`` of run.sh's and run-keep.sh's compares (experiments/noop-ieee36 and
experiments/noop-ieee36-keep) and, where train-episodes.sh has run, its evaluations on 45 augmented
training episodes; prints one markdown table per set of episodes (each seed's mean survival, the
mean ± std over seeds with the population std the compare's tables give, SafetyCost, how many
run-episodes are lost, and on how many of the episodes doing nothing loses the policy lasts longer)
and writes ``noop.png`` beside this script: each seed's survival as a dot, doing
nothing's and greedy's as lines.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).parent
EXPERIMENTS = Path("experiments")
METHODS = [
    "sac",
    "sac+unmasked",
    "sac+noop-keep",
    "safety-sac",
    "safety-sac+unmasked",
    "safety-sac+noop-keep",
]
COLOURS = {"": "#c84", "+unmasked": "#48c", "+noop-keep": "#4a4"}


def held_out() -> dict[str, dict]:
    """Every method's and reference's results.json entry, the references from run.sh's compare."""
    rows: dict[str, dict] = {}
    for folder in ("noop-ieee36", "noop-ieee36-keep"):
        path = EXPERIMENTS / folder / "results.json"
        if path.exists():
            for key, value in json.loads(path.read_text()).items():
                rows.setdefault(key, value)
    return rows


def training_episodes() -> dict[str, dict]:
    """train-episodes.sh's evaluations: per label, per-seed means and episodes (as held_out's)."""
    rows: dict[str, dict] = {}
    base = EXPERIMENTS / "noop-ieee36" / "train-episodes"
    for label in ["do-nothing", *METHODS]:
        path = base / label / "results.json"
        if not path.exists():
            continue
        results = json.loads(path.read_text())["results"]
        per_seed = [r["mean"] for r in results.values()]
        episodes = [e for r in results.values() for e in r["episodes"]]
        rows[label] = {"per_seed": per_seed, "episodes": episodes}
    return rows


def lost(run: dict) -> str:
    """How many of the run's episodes (run-episodes: every seed's) end before their last step."""
    episodes = run["episodes"]
    return f"{sum(e['survival_steps'] < e['episode_length'] for e in episodes)} / {len(episodes)}"


def lasts_longer(run: dict, reference: dict) -> str:
    """On the episodes the reference loses, how many of the run's (run-episodes) last longer."""
    reference_lost = {
        (e["scenario"], e["seed"]): e["survival_steps"]
        for e in reference["episodes"]
        if e["survival_steps"] < e["episode_length"]
    }
    mine = [e for e in run["episodes"] if (e["scenario"], e["seed"]) in reference_lost]
    longer = sum(e["survival_steps"] > reference_lost[(e["scenario"], e["seed"])] for e in mine)
    shorter = sum(e["survival_steps"] < reference_lost[(e["scenario"], e["seed"])] for e in mine)
    return f"{longer} / {len(mine)} ({shorter} shorter)"


def table(title: str, rows: dict[str, dict]) -> list[tuple[str, list[float]]]:
    print(f"\n{title}\n")
    print(
        "| method | survival per seed | mean ± std over seeds | SafetyCost | run-episodes lost "
        "| longer where doing nothing loses |"
    )
    print("|---|---|---|---|---|---|")
    reference = rows["do-nothing"]
    ref_survival = statistics.fmean(e["survival_steps"] for e in reference["episodes"])
    print(f"| do-nothing | {ref_survival:.1f} | | | {lost(reference)} | |")
    if "greedy" in rows:
        greedy = statistics.fmean(e["survival_steps"] for e in rows["greedy"]["episodes"])
        print(f"| greedy | {greedy:.1f} | | | {lost(rows['greedy'])} | |")
    dots = []
    for method in METHODS:
        if method not in rows:
            continue
        seeds = [s["survival_steps"] for s in rows[method]["per_seed"]]
        costs = [s["safety_cost"] for s in rows[method]["per_seed"]]
        spread = statistics.pstdev(seeds)
        cost_spread = statistics.pstdev(costs)
        print(
            f"| {method} | {', '.join(f'{s:.1f}' for s in seeds)} | "
            f"{statistics.fmean(seeds):.1f} ± {spread:.1f} | "
            f"{statistics.fmean(costs):.3f} ± {cost_spread:.3f} | {lost(rows[method])} | "
            f"{lasts_longer(rows[method], reference)} |"
        )
        dots.append((method, seeds))
    return dots


def main() -> None:
    print("# noop-ieee36, per seed (`python docs/results/noop-ieee36/plot.py`, from the repository root)")
    panels = []
    rows = held_out()
    panels.append(("9 held-out episodes", table("Held out (9 episodes per seed)", rows), rows))
    train = training_episodes()
    if "do-nothing" in train and len(train) > 1:
        title = "45 augmented training episodes per seed"
        panels.append((title, table(title.capitalize(), train), train))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 4.4), squeeze=False)
    for ax, (title, dots, rows) in zip(axes[0], panels, strict=True):
        for y, (method, seeds) in enumerate(dots):
            variant = method[method.index("+") :] if "+" in method else ""
            ax.scatter(seeds, [y] * len(seeds), color=COLOURS[variant], zorder=3)
        for name, style in (("do-nothing", ":"), ("greedy", "--")):
            if name in rows:
                value = statistics.fmean(e["survival_steps"] for e in rows[name]["episodes"])
                ax.axvline(value, color="k", linestyle=style, linewidth=1, label=f"{name} {value:.1f}")
        ax.set_yticks(range(len(dots)), [m for m, _ in dots])
        ax.invert_yaxis()
        ax.set_xlim(0, 880)
        ax.set_xlabel("survival (steps of 864), one dot per seed")
        ax.set_title(f"ieee36, pure, 10k steps: {title}", fontsize=10)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, frameon=False)
    fig.tight_layout()
    fig.savefig(HERE / "noop.png", dpi=110)
    print("\n![each seed's survival](noop.png)")


if __name__ == "__main__":
    main()
