"""parts-<grid>: the three held-out evaluations of a parts run.sh (pure as trained, pure as chosen,
shielded) of the same runs as one table, one row per method and way of acting, and ``parts.png``.
Run from the repository root after that grid's run.sh:

    python docs/results/parts-ieee36/summarise.py ieee36 > docs/results/parts-ieee36/tables.md
    python docs/results/parts-ieee36/summarise.py ieee118 > docs/results/parts-ieee118/tables.md
    python docs/results/parts-ieee36/summarise.py ieee36-neurips > docs/results/parts-ieee36-neurips/tables.md
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from magrid.experiments.spec import results

# per grid: the methods, and each way of acting as (folder, its label suffix, what the row says),
# as that grid's run.sh fixed them
GRIDS = {
    "ieee36": (
        ["safety-sac", "safety-sac+teacher", "ours", "ours+teacher"],
        {
            "pure": ("pure", "", "pure, as trained (the reward gate from 0.85)"),
            "pure-chosen": ("pure-chosen", "", "pure, the actors' gate from 0.95"),
            "shielded": ("shielded", "+shield16", "shielded, K = 16"),
        },
    ),
    "ieee36-neurips": (
        ["safety-sac", "safety-sac+teacher", "ours", "ours+teacher"],
        {
            "pure": ("pure", "", "pure, as trained (the reward gate from 0.85)"),
            "pure-chosen": ("pure-chosen", "", "pure, the actors' gate from 0.85"),
            "pure-actors-0.95": ("pure-actors-0.95", "", "pure, the actors' gate from 0.95"),
            "shielded": ("shielded", "+shield16", "shielded, K = 16"),
        },
    ),
    "ieee118": (
        ["safety-sac", "safety-sac+teacher"],
        {
            "pure": ("pure", "", "pure, as trained (the actors' gate from 0.99)"),
            "pure-chosen": ("pure-chosen", "", "pure, the reward gate with a margin of 1"),
            "shielded": ("shielded", "+shield16", "shielded, K = 16"),
        },
    ),
}
GRID = sys.argv[1] if len(sys.argv) > 1 else "ieee36"
E = Path(f"experiments/parts-{GRID}")
OUT = Path(__file__).parent.parent / f"parts-{GRID}"
METHODS, ACTING = GRIDS[GRID]


def lost_episodes(reference: dict) -> dict[tuple[str, int], int]:
    """Doing nothing's losses: (scenario, seed) -> the step it ends at."""
    return {
        (e["scenario"], e["seed"]): e["survival_steps"]
        for e in reference["episodes"]
        if e["survival_steps"] < e["episode_length"]
    }


def held_out(folder: str) -> dict[str, dict]:
    """One way of acting's evaluations: ``folder``'s, and ``ours-<folder>``'s where a run.sh trained
    untaught ours in folders of its own (ieee36-neurips)."""
    evaluations = results(E / folder)
    if (E / f"ours-{folder}").is_dir():
        evaluations.update(results(E / f"ours-{folder}"))
    return evaluations


def main() -> None:
    evaluations = {name: held_out(folder) for name, (folder, _, _) in ACTING.items()}
    references = evaluations["pure"]
    nothing, greedy = references["do-nothing"], references["greedy"]
    lost = lost_episodes(nothing)
    length = int(nothing["episodes"][0]["episode_length"])
    print(
        f"{GRID}, 9 held-out episodes per run, 3 training seeds x 10,000 grid steps (mean ± std over seeds; "
        f"the references over episodes); `docs/results/parts-{GRID}/run.sh`.\n"
    )
    played = len(nothing["episodes"])
    head = (
        f"| method | acting | survival of {length} | SafetyCost | voltage % | longer than doing nothing "
        f"where it fails (of its {len(lost)} losses x 3 runs) | shorter than doing nothing (of {played} x 3) "
        "| shield overrode the policy, % | decision ms, danger steps |"
    )
    print(head)
    print("|---|---|---|---|---|---|---|---|---|")
    for name, entry in (("do-nothing", nothing), ("greedy", greedy)):
        on = [e for e in entry["episodes"] if (e["scenario"], e["seed"]) in lost]
        longer = sum(e["survival_steps"] > lost[(e["scenario"], e["seed"])] for e in on)
        shorter = sum(e["survival_steps"] < nothing_steps(nothing, e) for e in entry["episodes"])
        print(
            f"| {name} | | {entry['mean']['survival_steps']:.1f} | {entry['mean']['safety_cost']:.3f} | "
            f"{entry['mean']['voltage_violation_rate']:.2f} | {longer} of {len(on)} | "
            f"{shorter} of {played} | | "
            f"{entry['mean']['decision_ms_danger']:.1f} |"
        )
    bars: dict[str, list[float]] = {}
    for method in METHODS:
        for name, (_, suffix, what) in ACTING.items():
            entry = evaluations[name].get(method + suffix)
            if entry is None:
                continue
            on = [e for e in entry["episodes"] if (e["scenario"], e["seed"]) in lost]
            longer = sum(e["survival_steps"] > lost[(e["scenario"], e["seed"])] for e in on)
            shorter = sum(e["survival_steps"] < nothing_steps(nothing, e) for e in entry["episodes"])
            mean, std = entry["mean"], entry["std"]
            print(
                f"| {method} | {what} | {mean['survival_steps']:.1f} ± {std['survival_steps']:.1f} | "
                f"{mean['safety_cost']:.3f} ± {std['safety_cost']:.3f} | "
                f"{mean['voltage_violation_rate']:.2f} | "
                f"{longer} of {len(on)} | {shorter} of {len(entry['episodes'])} | "
                f"{mean.get('shield_override_rate', 0):.1f} | "
                f"{mean['decision_ms_danger']:.1f} |"
            )
            bars.setdefault(method, []).append(mean["survival_steps"])
    print(
        "\nThe references' rows are over their 9 episodes; a method's counts are over its 3 runs' episodes.  "
        "Decision times are each evaluation's own (the references ran with the pure compare): "
        "machine-dependent, not the time bar, which scripts/bench_step.py measures in one process."
    )
    plot(bars, nothing["mean"]["survival_steps"], greedy["mean"]["survival_steps"], length)


def nothing_steps(nothing: dict, episode: dict) -> int:
    steps = {(e["scenario"], e["seed"]): e["survival_steps"] for e in nothing["episodes"]}
    return steps[(episode["scenario"], episode["seed"])]


def plot(bars: dict[str, list[float]], nothing: float, greedy: float, length: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [what.split(" (")[0] for _, _, what in ACTING.values()]
    x = np.arange(len(bars))
    width = 0.8 / len(labels)
    fig, ax = plt.subplots(figsize=(8, 4.6))
    for i, label in enumerate(labels):
        ax.bar(x + i * width, [v[i] for v in bars.values()], width, label=label)
    ax.axhline(nothing, color="black", linestyle="--", label="do-nothing")
    ax.axhline(greedy, color="grey", linestyle=":", label="greedy")
    ax.set_xticks(x + width * (len(labels) - 1) / 2, list(bars))
    ax.set_ylabel(f"held-out survival (of {length})")
    low = min(nothing, *(min(v) for v in bars.values()))
    ax.set_ylim(low - (length - low) * 0.3, length + (length - low) * 0.1)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3)
    ax.set_title(f"{GRID}: each part's effect (3 seeds x 10k steps, 9 held-out episodes)")
    fig.tight_layout()
    fig.savefig(OUT / "parts.png", dpi=120, bbox_inches="tight")
    print(f"wrote {OUT / 'parts.png'}", file=sys.stderr)


if __name__ == "__main__":
    main()
