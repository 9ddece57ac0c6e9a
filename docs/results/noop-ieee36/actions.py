"""What the pure policies of noop-ieee36 ran on the held-out episodes: real changes and no-ops.

Reads every run's held-out ``steps.csv`` (``magrid compare``'s ``eval/<label>/seed-<s>/``, of each
folder given) and follows each substation's configuration through each episode from the reference
topology the episode starts in (every element on bus 1): an executed configuration equal to where its
substation is now is a no-op (possible only with ``noop_configs: allow``, the +unmasked runs; +noop-keep
maps it to keep, so it is not in its steps); one that puts an element on bus 2 is a split, from the
reference or from another split (a re-split); the rest (every element back on bus 1) is a merge, safe
mode's revert included.  Counts per run-episode, and how many substations stand split on an average
step, so the masking's effect shows as what the policies did.  Lines a protection or maintenance
disconnected are not followed (the text names the configuration, not the grid's state), so "no-op" is
exact only while the substation's lines are connected.

    python docs/results/noop-ieee36/actions.py experiments/noop-ieee36 experiments/noop-ieee36-keep \\
      > docs/results/noop-ieee36/actions.md
"""

from __future__ import annotations

import csv
import statistics
import sys
from collections import defaultdict
from pathlib import Path


def episode_counts(rows: list[dict[str, str]]) -> dict[str, float]:
    """Splits, re-splits, merges and no-ops executed in one episode's steps, how many substations
    stand split on an average step, and its survival."""
    where: dict[str, str] = {}  # substation -> its configuration's text, absent: the reference
    counts = {"splits": 0, "re-splits": 0, "merges": 0, "no-ops": 0}
    split_steps, last_step = 0, 0  # substation-steps spent split
    for row in rows:
        step = int(row["step"])
        split_steps += len(where) * (step - last_step)
        last_step = step
        if row["action"] == "do nothing" or not row["subs"]:
            continue
        parts = [p for p in row["action"].split("; ") if not p.startswith("reconnect line")]
        subs = row["subs"].split(";")
        if len(subs) > 1:  # several substations at once: safe mode's revert (every element to bus 1)
            counts["merges"] += len(subs)
            for sub in subs:
                where.pop(sub, None)
            continue
        sub, config = subs[0], "; ".join(parts)
        reference = "bus2" not in config
        now = where.get(sub)
        if (now is None and reference) or now == config:
            counts["no-ops"] += 1
        elif reference:
            counts["merges"] += 1
        else:
            counts["re-splits" if now is not None else "splits"] += 1
        if reference:
            where.pop(sub, None)
        else:
            where[sub] = config
    counts["survival"] = last_step
    counts["split substations"] = split_steps / max(last_step, 1)
    return counts


def mean(episodes: list[dict[str, float]], key: str) -> float:
    return statistics.fmean(e[key] for e in episodes)


def main(folders: list[str]) -> None:
    table: dict[str, list[dict[str, float]]] = defaultdict(list)
    paths = [p for folder in folders for p in sorted(Path(folder, "eval").glob("*/seed-*/steps.csv"))]
    for steps in paths:
        label = steps.parent.parent.name
        episodes: dict[tuple[str, str], list[dict[str, str]]] = defaultdict(list)
        with steps.open() as f:
            for row in csv.DictReader(f):
                episodes[(row["scenario"], row["seed"])].append(row)
        table[label] += [episode_counts(rows) for rows in episodes.values()]
    print(
        "| label | run-episodes | survival | splits from the reference / episode | re-splits / episode "
        "| merges / episode | no-ops / episode | substations split, average step |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for label, eps in table.items():
        print(
            f"| {label} | {len(eps)} | {mean(eps, 'survival'):.1f} | {mean(eps, 'splits'):.1f} | "
            f"{mean(eps, 're-splits'):.1f} | {mean(eps, 'merges'):.1f} | {mean(eps, 'no-ops'):.1f} | "
            f"{mean(eps, 'split substations'):.2f} |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
