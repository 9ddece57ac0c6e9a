"""Every candidate of a ``magrid choose`` folder's ``choice.yaml`` as one line, ``INDEX<TAB>--set ...``,
written the way ``magrid choose`` prints its chosen options (``option_text``), for the shell loops that
play each candidate again (held-all.sh here and in ../choose-neurips/, ../choose-neurips/gain-choice.sh):

    python docs/results/choose-ieee36/candidate_flags.py experiments/choose-ieee36/choice/choice.yaml
"""

from __future__ import annotations

import sys
from pathlib import Path

import yaml

from magrid.experiments.choose import option_text

if __name__ == "__main__":
    for index, row in enumerate(yaml.safe_load(Path(sys.argv[1]).read_text())["candidates"]):
        print(f"{index}\t" + " ".join(f"--set {k}={option_text(v)}" for k, v in row["options"].items()))
