"""Where the shielded runs' gap to greedy on ieee36-neurips comes from, episode by episode (README:
"The shield's gap to greedy, episode by episode").

The held-out means (survival 772.7-775.0 against greedy's 780.3, SafetyCost 1.542-1.593 against
1.460) are averages over 9 episodes; this prints each episode's survival and SafetyCost for doing
nothing, greedy and every shielded run (the compare's `results.json` files, nothing is played), and
how much of the mean gap each episode makes.  Run from the repository root after run.sh (and
cost-none.sh for its `shielded-none` rows), about a second:

    python docs/results/parts-ieee36-neurips/by_episode.py > docs/results/parts-ieee36-neurips/by-episode.md
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

EXPERIMENT = Path("experiments/parts-ieee36-neurips")
FOLDERS = {"shielded": "the paper's cost (as chosen)", "shielded-none": "`shield_cost none` (ablation)"}


def episodes(results: Path) -> list[dict]:
    return json.loads(results.read_text())["episodes"]


def runs_of(evaluations: Path) -> dict[str, list[list[dict]]]:
    """Each shielded method's runs (one list of episodes per seed) in one compare's ``eval/``."""
    return {
        method.name: [episodes(p) for p in sorted(method.glob("seed-*/results.json"))]
        for method in sorted(evaluations.iterdir())
        if method.name not in ("do-nothing", "greedy") and any(method.glob("seed-*/results.json"))
    }


def table(folder: str) -> list[str]:
    evaluations = EXPERIMENT / folder / "eval"
    nothing = episodes(evaluations / "do-nothing" / "results.json")
    greedy = episodes(evaluations / "greedy" / "results.json")
    methods = runs_of(evaluations)
    untaught_ours = EXPERIMENT / f"ours-{folder}" / "eval"  # run.sh's last step, in folders of its own
    if untaught_ours.is_dir():
        methods.update(runs_of(untaught_ours))
    header = "| episode | do-nothing | greedy | " + " | ".join(methods) + " |"
    lines = [header, "|" + "---|" * (3 + len(methods))]
    gaps = {m: [0.0, 0.0] for m in methods}  # the mean gap to greedy: survival, SafetyCost
    for index, (n, g) in enumerate(zip(nothing, greedy, strict=True)):
        cells = [
            f"{n['survival_steps']} / {n['safety_cost']:.3f}",
            f"{g['survival_steps']} / {g['safety_cost']:.3f}",
        ]
        for method, runs in methods.items():
            survival = [run[index]["survival_steps"] for run in runs]
            cost = [run[index]["safety_cost"] for run in runs]
            mean_survival, mean_cost = sum(survival) / len(runs), sum(cost) / len(runs)
            gaps[method][0] += (mean_survival - g["survival_steps"]) / len(greedy)
            gaps[method][1] += (mean_cost - g["safety_cost"]) / len(greedy)
            same = all(s == g["survival_steps"] for s in survival) and all(
                abs(c - g["safety_cost"]) < 5e-4 for c in cost
            )
            cell = f"{mean_survival:.1f} / {mean_cost:.3f}"
            cells.append(f"= greedy ({cell})" if same else f"**{cell}**")
        lines.append(f"| {index} | " + " | ".join(cells) + " |")
    lines.append(
        "| mean gap to greedy (survival / SafetyCost) | | | "
        + " | ".join(f"{s:+.1f} / {c:+.3f}" for s, c in gaps.values())
        + " |"
    )
    return lines


def main() -> None:
    print("# ieee36-neurips, held out: each episode's survival / SafetyCost (shielded: mean over 3 seeds)\n")
    print("Made by `python docs/results/parts-ieee36-neurips/by_episode.py` (reads the compares' results).")
    print("`= greedy`: every seed's survival and SafetyCost equal greedy's (to 0.0005); bold: they differ.\n")
    for folder, what in FOLDERS.items():
        if not (EXPERIMENT / folder / "eval").is_dir():
            print(f"({folder}: not run here)", file=sys.stderr)
            continue
        print(f"## {folder}: {what}\n")
        print("\n".join(table(folder)) + "\n")


if __name__ == "__main__":
    main()
