"""choose-ieee36: each candidate's mean survival on the 45 augmented training episodes (where
`magrid choose` chose) beside its survival held out (held-all.sh: the ablation), doing nothing's line
on each.  Run from the repository root after run.sh and held-all.sh:

    python docs/results/choose-ieee36/plot.py experiments/choose-ieee36 \
        docs/results/choose-ieee36/held-out.png
    # screen.sh's choice beside the same held-out runs (CHOICE=screened bash held-all.sh):
    python docs/results/choose-ieee36/plot.py experiments/choose-ieee36 \
        docs/results/choose-ieee36/held-out-screened.png screened
    # another grid's folder (../choose-neurips/: held-all.sh there, references from its compare):
    python docs/results/choose-ieee36/plot.py experiments/choose-neurips \
        docs/results/choose-neurips/held-out-screened.png screened --grid ieee36-neurips \
        --method ours+teacher --bar 571.9 --references experiments/choose-neurips/ours/eval
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import yaml


def short(label: str) -> str:
    """``act_rho=0.95 gate=actor gate_margin=1`` as ``0.95\nactor\nmargin 1`` (null: the runs' 0.85)."""
    if label == "as trained":
        return "as trained\n(0.85\nreward\nmargin 0)"
    words = dict(part.split("=") for part in label.split())
    rho = "0.85" if words.get("act_rho", "null") == "null" else words["act_rho"]
    return f"{rho}\n{words.get('gate', 'reward')}\nmargin {words.get('gate_margin', '0')}"


def held_references(folder: Path) -> dict[str, float]:
    """Doing nothing's held-out survival: one ``results.json`` of references, or a compare's ``eval/``."""
    files = [folder / "results.json"] if (folder / "results.json").exists() else folder.glob("*/results.json")
    survival = {}
    for path in files:
        for name, block in json.loads(path.read_text())["results"].items():
            survival[name] = block["mean"]["survival_steps"]
    return survival


def main(
    folder: Path,
    out: Path,
    choice_name: str = "choice",
    grid: str = "ieee36",
    method: str = "safety-sac+teacher (D0+D1)",
    bar: float = 841.3,
    references: Path | None = None,
) -> None:
    choice = yaml.safe_load((folder / choice_name / "choice.yaml").read_text())
    rows = choice["candidates"]
    held = []
    for i in range(len(rows)):
        results = json.loads((folder / "held-all" / str(i) / "results.json").read_text())["results"]
        held.append([block["mean"]["survival_steps"] for block in results.values()])
    nothing_held = held_references(references or folder / "held-references")["do-nothing"]
    labels = [short(r["label"]) for r in rows]
    x = np.arange(len(rows))
    fig, (train, test) = plt.subplots(1, 2, figsize=(13, 4.8), sharey=False)
    for ax, values, nothing, title in (
        (
            train,
            [r["survival_per_run"] for r in rows],
            choice["do_nothing"]["survival_steps"],
            (
                f"the {choice['episodes']} of {choice['screen']} augmented training episodes"
                " where doing nothing survives least"
                if choice.get("screen")
                else f"{choice['episodes']} augmented training episodes"
            )
            + " (where it chose)",
        ),
        (test, held, nothing_held, "9 held-out episodes (ablation)"),
    ):
        means = [np.mean(v) for v in values]
        colours = ["tab:orange" if r["label"] == choice["chosen_label"] else "tab:blue" for r in rows]
        ax.bar(x, means, color=colours, yerr=[np.std(v) for v in values], capsize=3)
        for i, v in enumerate(values):
            ax.plot([i] * len(v), v, "k.", markersize=4)
        ax.axhline(nothing, color="grey", linestyle="--", label=f"do-nothing {nothing:.1f}")
        if ax is test:
            ax.axhline(bar, color="tab:red", linestyle=":", label=f"issue #12's bar {bar}")
        highest = max(max(max(v) for v in values), bar if ax is test else 0)
        top = min(870, highest + 20)  # room above the runs (and the bar), never past 864
        ax.set_ylim(max(0, min(min(min(v) for v in values), nothing) - 15), top)
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("mean survival (steps of 864), per run as dots")
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle(f"{grid}, {method}, pure policy: every candidate (chosen in orange)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("choice_name", nargs="?", default="choice")
    parser.add_argument("--grid", default="ieee36")
    parser.add_argument("--method", default="safety-sac+teacher (D0+D1)")
    parser.add_argument("--bar", type=float, default=841.3)
    parser.add_argument("--references", type=Path, help="held-out references (FOLDER/held-references)")
    args = parser.parse_args()
    main(args.folder, args.out, args.choice_name, args.grid, args.method, args.bar, args.references)
