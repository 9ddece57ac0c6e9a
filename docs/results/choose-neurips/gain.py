"""choose-neurips: which of the 360 screened training episodes a screen ranked by the greedy expert's
gain over doing nothing would keep, beside the 45 that doing nothing's survival kept (an analysis for
the idea in README.md; nothing is chosen from it).  Run from the repository root after ablations.sh:

    python docs/results/choose-neurips/gain.py experiments/choose-neurips
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np
import yaml

from magrid.experiments.choose import candidate_figures, pick


def by_seed(path: Path, agent: str) -> dict[int, dict]:
    return {e["seed"]: e for e in json.loads(path.read_text())["results"][agent]["episodes"]}


def main(folder: Path, n: int = 45) -> None:
    nothing = by_seed(folder / "screened" / "screen" / "results.json", "do-nothing")
    greedy = by_seed(folder / "greedy-screen" / "results.json", "greedy")
    first_rho = {}
    with (folder / "screened" / "screen" / "steps.csv").open() as steps:
        for row in csv.DictReader(steps):
            if row["step"] == "1":
                first_rho[int(row["seed"])] = float(row["max_rho"])
    base = min(nothing)
    kept = {
        base + i for i in yaml.safe_load((folder / "screened" / "choice.yaml").read_text())["episode_indices"]
    }

    def share(e: dict) -> float:
        return e["survival_steps"] / e["episode_length"]

    gain = {s: share(greedy[s]) - share(nothing[s]) for s in nothing}
    steps_gained = {s: greedy[s]["survival_steps"] - nothing[s]["survival_steps"] for s in nothing}
    by_gain = sorted(nothing, key=lambda s: (-gain[s], share(nothing[s]), s))[:n]
    print(
        f"doing nothing loses {sum(e['game_over'] for e in nothing.values())} of {len(nothing)}; "
        f"greedy loses {sum(e['game_over'] for e in greedy.values())}, "
        f"outlives doing nothing on {sum(gain[s] > 0 for s in nothing)}, "
        f"shorter on {sum(gain[s] < 0 for s in nothing)}"
    )
    print("| set | doing nothing: survival | greedy: survival | greedy's gain | max rho at step 1 (median) |")
    print("|---|---|---|---|---|")
    for name, seeds in (
        ("kept by doing nothing's survival", kept),
        ("kept by greedy's gain", set(by_gain)),
        ("all 360", set(nothing)),
    ):
        print(
            f"| {name} | {np.mean([nothing[s]['survival_steps'] for s in seeds]):.1f} | "
            f"{np.mean([greedy[s]['survival_steps'] for s in seeds]):.1f} | "
            f"{np.mean([steps_gained[s] for s in seeds]):.1f} steps | "
            f"{np.median([first_rho[s] for s in seeds]):.3f} |"
        )
    print(f"in both sets: {len(kept & set(by_gain))} of {n}")
    indices = sorted(s - base for s in by_gain)
    (folder / "gain-indices.txt").write_text(",".join(map(str, indices)) + "\n")  # for gain-choice.sh
    rank_candidates(folder, indices, {s - base: e for s, e in nothing.items()})


def rank_candidates(folder: Path, indices: list[int], nothing: dict[int, dict]) -> None:
    """Where gain-choice.sh has played candidates on the gain-kept episodes (all, or those it was
    given): the choice ``magrid choose`` would make among them (its own figures and rule)."""
    rows = yaml.safe_load((folder / "screened" / "choice.yaml").read_text())["candidates"]
    played = [(row, folder / "gain-candidates" / str(i) / "results.json") for i, row in enumerate(rows)]
    reference = {"episodes": [nothing[i] for i in indices]}
    ranked = []
    for row, path in played:
        if path.exists():
            figures = candidate_figures(json.loads(path.read_text()), reference)
            ranked.append({"label": row["label"], **figures})
    if not ranked:
        return
    mean_nothing = np.mean([e["survival_steps"] for e in reference["episodes"]])
    print(f"{len(ranked)} of the {len(rows)} candidates played; doing nothing {mean_nothing:.1f}")
    chosen = pick(ranked)
    print("| setting | survival (per run) | SafetyCost | shorter / longer than doing nothing |")
    print("|---|---|---|---|")
    for i, row in enumerate(ranked):
        label = f"**{row['label']} (chosen)**" if i == chosen else row["label"]
        runs = ", ".join(f"{v:.1f}" for v in row["survival_per_run"])
        print(
            f"| {label} | {row['survival_steps']:.1f} ({runs}) | {row['safety_cost']:.3f} | "
            f"{row['run_episodes_shorter_than_do_nothing']} / {row['run_episodes_longer_than_do_nothing']} |"
        )


if __name__ == "__main__":
    main(Path(sys.argv[1]))
