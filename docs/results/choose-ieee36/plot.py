"""choose-ieee36: each candidate's mean survival on the 45 augmented training episodes (where
`magrid choose` chose) beside its survival held out (held-all.sh: the ablation), doing nothing's line
on each.  Run from the repository root after run.sh and held-all.sh:

    python docs/results/choose-ieee36/plot.py experiments/choose-ieee36 \
        docs/results/choose-ieee36/held-out.png
    # screen.sh's choice beside the same held-out runs (CHOICE=screened bash held-all.sh):
    python docs/results/choose-ieee36/plot.py experiments/choose-ieee36 \
        docs/results/choose-ieee36/held-out-screened.png screened
"""

from __future__ import annotations

import json
import sys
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


def main(folder: Path, out: Path, choice_name: str = "choice") -> None:
    choice = yaml.safe_load((folder / choice_name / "choice.yaml").read_text())
    rows = choice["candidates"]
    held = []
    for i in range(len(rows)):
        results = json.loads((folder / "held-all" / str(i) / "results.json").read_text())["results"]
        held.append([block["mean"]["survival_steps"] for block in results.values()])
    references = json.loads((folder / "held-references" / "results.json").read_text())["results"]
    labels = [short(r["label"]) for r in rows]
    x = np.arange(len(rows))
    fig, (train, test) = plt.subplots(1, 2, figsize=(13, 4.8), sharey=False)
    for ax, values, nothing, title in (
        (
            train,
            [r["survival_per_run"] for r in rows],
            choice["do_nothing"]["survival_steps"],
            (
                "the 45 of 360 augmented training episodes where doing nothing survives least"
                if choice.get("screen")
                else "45 augmented training episodes"
            )
            + " (where it chose)",
        ),
        (test, held, references["do-nothing"]["mean"]["survival_steps"], "9 held-out episodes (ablation)"),
    ):
        means = [np.mean(v) for v in values]
        colours = ["tab:orange" if r["label"] == choice["chosen_label"] else "tab:blue" for r in rows]
        ax.bar(x, means, color=colours, yerr=[np.std(v) for v in values], capsize=3)
        for i, v in enumerate(values):
            ax.plot([i] * len(v), v, "k.", markersize=4)
        ax.axhline(nothing, color="grey", linestyle="--", label=f"do-nothing {nothing:.1f}")
        if ax is test:
            ax.axhline(841.3, color="tab:red", linestyle=":", label="issue #12's bar 841.3")
        top = min(870, max(max(v) for v in values) + 20)  # room above the runs, never past 864
        ax.set_ylim(min(min(min(v) for v in values), nothing) - 15, top)
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel("mean survival (steps of 864), per run as dots")
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle("ieee36, safety-sac+teacher (D0+D1), pure policy: every candidate (chosen in orange)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]), *sys.argv[3:4])
