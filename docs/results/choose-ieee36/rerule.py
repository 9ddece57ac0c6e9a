"""A finished ``magrid choose`` folder ranked again by another rule, playing nothing: its evaluations
are copied to a new folder and the same spec, with ``rule`` changed, chooses there (every candidate's
results are reused as a resumed choose reuses them).  Run from the repository root:

    python docs/results/choose-ieee36/rerule.py experiments/choose-neurips/screened \
        experiments/choose-neurips/screened-confident confident
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import yaml

from magrid.config import ChoiceSpec
from magrid.experiments.choose import SPEC, choose, lead


def main(source: Path, target: Path, rule: str) -> None:
    spec = ChoiceSpec(**yaml.safe_load((source / SPEC).read_text())).model_copy(update={"rule": rule})
    if not target.exists():
        shutil.copytree(source, target, ignore=shutil.ignore_patterns(SPEC, "choice.*"))
    played: list[object] = []
    choice = choose(spec, target, on_episode=played.append)
    if played:
        raise SystemExit(f"{source}: {len(played)} episodes were played again: not a finished choice")
    print(f"{target}: chosen {choice['chosen_label']}.  {lead(choice)}")


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3])
