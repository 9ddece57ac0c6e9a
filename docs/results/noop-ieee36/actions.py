"""What the pure policies of noop-ieee36 ran on the held-out episodes: real changes and no-ops.

Reads every run's held-out ``steps.csv`` (``magrid compare``'s ``eval/<label>/seed-<s>/``) and follows
each substation's configuration through each episode from the reference topology the episode starts in
(every element on bus 1): an executed configuration equal to where its substation is now is a no-op
(possible only with ``noop_configs: allow``, the +unmasked runs); one that puts an element on bus 2 is
a split; the rest (every element back on bus 1) is a merge, safe mode's revert included.  Counts per
run-episode, and the survival of the run-episodes with and without a split, so the masking's effect
shows as what the policies did.  Lines a protection or maintenance disconnected are not followed (the
text names the configuration, not the grid's state), so "no-op" is exact only while the substation's
lines are connected.

    python docs/results/noop-ieee36/actions.py experiments/noop-ieee36 > docs/results/noop-ieee36/actions.md
"""

from __future__ import annotations

import csv
import statistics
import sys
from collections import defaultdict
from pathlib import Path


def episode_counts(rows: list[dict[str, str]]) -> dict[str, float]:
    """Splits, merges and no-ops executed in one episode's steps, and its survival."""
    where: dict[str, str] = {}  # substation -> its configuration's text, absent: the reference
    counts = {"splits": 0, "merges": 0, "no-ops": 0}
    for row in rows:
        if row["action"] == "do nothing" or not row["subs"]:
            continue
        parts = [p for p in row["action"].split("; ") if not p.startswith("reconnect line")]
        subs = row["subs"].split(";")
        if len(subs) > 1:  # several substations at once: safe mode's revert (every element to bus 1)
            counts["merges"] += len(subs)
            for sub in subs:
                where.pop(sub, None)
            continue
        for sub, config in [(subs[0], "; ".join(parts))]:
            reference = "bus2" not in config
            now = where.get(sub)
            if (now is None and reference) or now == config:
                counts["no-ops"] += 1
            elif reference:
                counts["merges"] += 1
            else:
                counts["splits"] += 1
            where[sub] = config
            if reference:
                where.pop(sub, None)
    counts["survival"] = max(int(r["step"]) for r in rows)
    return counts


def mean(episodes: list[dict[str, float]], key: str) -> float:
    return statistics.fmean(e[key] for e in episodes)


def main(folder: str) -> None:
    table: dict[str, list[dict[str, float]]] = defaultdict(list)
    for steps in sorted(Path(folder, "eval").glob("*/seed-*/steps.csv")):
        label = steps.parent.parent.name
        episodes: dict[tuple[str, str], list[dict[str, str]]] = defaultdict(list)
        with steps.open() as f:
            for row in csv.DictReader(f):
                episodes[(row["scenario"], row["seed"])].append(row)
        table[label] += [episode_counts(rows) for rows in episodes.values()]
    print(
        "| label | run-episodes | splits / episode | merges / episode | no-ops / episode | "
        "episodes with a split | their survival | survival of the rest |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for label, eps in table.items():
        split = [e["survival"] for e in eps if e["splits"] > 0]
        rest = [e["survival"] for e in eps if e["splits"] == 0]

        print(
            f"| {label} | {len(eps)} | {mean(eps, 'splits'):.1f} | {mean(eps, 'merges'):.1f} | "
            f"{mean(eps, 'no-ops'):.1f} | "
            f"{len(split)} | {statistics.fmean(split) if split else float('nan'):.1f} | "
            f"{statistics.fmean(rest) if rest else float('nan'):.1f} |"
        )


if __name__ == "__main__":
    main(sys.argv[1])
