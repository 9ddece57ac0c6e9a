"""imitate-share-ieee36: run.sh's runs beside the imitate_rho 1.0 runs of ../choose-ieee36/, on the
screened training episodes (what chooses) and held out.  Run from the repository root after run.sh:

    python docs/results/imitate-share-ieee36/summarise.py > docs/results/imitate-share-ieee36/tables.md
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from magrid.experiments.choose import candidate_figures, screened_reference

E = Path("experiments/imitate-share-ieee36")
C = Path("experiments/choose-ieee36")
BASE = "6-act_rho=0.95_gate=actor_gate_margin=0"  # the 1.0 runs' screened candidate, as run.sh acts


def evaluation(path: Path) -> dict:
    return json.loads((path / "results.json").read_text())


def per_run(summary: dict) -> tuple[list[float], list[float]]:
    blocks = summary["results"].values()
    return [b["mean"]["survival_steps"] for b in blocks], [b["mean"]["safety_cost"] for b in blocks]


def main() -> None:
    choice = yaml.safe_load((C / "screened" / "choice.yaml").read_text())
    screen = evaluation(C / "screened" / "screen")["results"]["do-nothing"]["episodes"]
    nothing_train = screened_reference(screen, choice["episode_indices"])
    folder = C / "screened" / "candidates" / BASE
    held_references = evaluation(E / "rho-0.95" / "eval" / "do-nothing")["results"]["do-nothing"]
    rows = {
        "1.0 (../choose-ieee36/)": (evaluation(folder), evaluation(C / "held-screened")),
        "0.95": (evaluation(E / "screened-0.95"), evaluation(E / "held-0.95")),
        "0.9": (evaluation(E / "screened-0.9"), evaluation(E / "held-0.9")),
    }
    print(
        "safety-sac+teacher on ieee36, 3 seeds x 10,000 grid steps, the actors' gate from 0.95; the 45 "
        "screened training episodes (../choose-ieee36/screened) choose, 9 held-out episodes report.  "
        f"Doing nothing: {nothing_train['mean']['survival_steps']:.2f} on the screened, "
        f"{held_references['mean']['survival_steps']:.1f} held out.\n"
    )
    print(
        "| imitate_rho | screened: survival (per run) | screened: SafetyCost | screened: shorter / longer "
        "than doing nothing (of 135) | held out: survival (per run) | held out: SafetyCost | held out: "
        "longer where doing nothing fails (of 6) | held out: shorter (of 27) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for label, (train, held) in rows.items():
        figures = candidate_figures(train, nothing_train)
        held_figures = candidate_figures(held, held_references)
        lost = {(e["scenario"], e["seed"]): e for e in held_references["episodes"] if e["game_over"]}
        longer = sum(
            e["survival_steps"] > lost[(e["scenario"], e["seed"])]["survival_steps"]
            for b in held["results"].values()
            for e in b["episodes"]
            if (e["scenario"], e["seed"]) in lost
        )
        survival, cost = per_run(train)
        held_survival, held_cost = per_run(held)
        print(
            f"| {label} | {np.mean(survival):.2f} ({', '.join(f'{v:.1f}' for v in survival)}) | "
            f"{np.mean(cost):.3f} | {figures['run_episodes_shorter_than_do_nothing']} / "
            f"{figures['run_episodes_longer_than_do_nothing']} | {np.mean(held_survival):.1f} "
            f"({', '.join(f'{v:.1f}' for v in held_survival)}) | {np.mean(held_cost):.3f} | {longer} | "
            f"{held_figures['run_episodes_shorter_than_do_nothing']} |"
        )


if __name__ == "__main__":
    main()
