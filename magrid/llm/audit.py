"""Per-proposer statistics of a run's refinement audit (``refinements.jsonl``).

One table answers "does the LLM help?": for each proposer that tried the run's transitions -- the run's
own (``llm`` for ours / ace / ace-safety, ``pgrl``) and its shadows (``refine.shadow``: the same
transitions, the same ``K`` tries, re-simulation and verdict, never appended) -- the tries, parse,
mapping and acceptance rates, the mean reward and safety-cost change of the accepted refinements, and
the time a try takes.  ``magrid report`` and ``magrid inspect`` print :func:`proposer_markdown`.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

SAME_ACTION = "the same action the agents executed"
ORDER = ("llm", "random", "pgrl")  # the table's row order; other sources follow by name


def is_mapped(record: dict[str, Any]) -> bool:
    """Whether a try's proposal became a legal joint action (simulated, or equal to the agents')."""
    return "reward_after" in record or record.get("reason") == SAME_ACTION


def main_records(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """The run's own tries (what trained it), without the shadow proposers' measurements."""
    return [r for r in records if not r.get("shadow")]


def proposer_rows(records: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row of statistics per proposer (``source``), the run's own first."""
    by_source: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by_source.setdefault(str(r.get("source", "?")), []).append(r)
    rank = {name: i for i, name in enumerate(ORDER)}
    names = sorted(by_source, key=lambda s: (any(r.get("shadow") for r in by_source[s]), rank.get(s, 99), s))
    return [_row(name, by_source[name]) for name in names]


def _row(name: str, records: list[dict[str, Any]]) -> dict[str, Any]:
    tries = len(records)
    accepted = [r for r in records if r.get("verdict") == "accepted"]
    transitions = {(r.get("round"), r.get("serial")) for r in records}
    improved = {(r.get("round"), r.get("serial")) for r in accepted}
    rounds = {r.get("round") for r in records}
    fresh = [r for r in records if "latency_s" in r and not r.get("cached")]
    answers = sum(int(r.get("llm_calls", 1)) for r in fresh)
    samples = [int(r.get("samples", 1)) for r in records if "latency_s" in r]
    return {
        "proposer": name,
        "shadow": any(r.get("shadow") for r in records),
        "transitions": len(transitions),
        "tries": tries,
        "parse_rate": sum(r.get("verdict") != "failed" for r in records) / max(tries, 1),
        "mapping_rate": sum(is_mapped(r) for r in records) / max(tries, 1),
        "acceptance_rate": len(accepted) / max(tries, 1),
        "accepted": len(accepted),
        "improved_transitions": len(improved) / max(len(transitions), 1),
        "accepted_per_round": len(accepted) / max(len(rounds), 1),
        "same_action_rate": sum(r.get("reason") == SAME_ACTION for r in records) / max(tries, 1),
        "reward_change": _mean([r["reward_after"] - r["reward_before"] for r in accepted]),
        "cost_change": _mean([r["cost_after"] - r["cost_before"] for r in accepted]),
        "seconds_per_try": _mean([float(r.get("seconds", 0.0)) for r in records]),
        "llm_seconds_per_answer": (sum(r["latency_s"] for r in fresh) / answers) if answers else None,
        "samples": max(samples) if samples else None,
    }


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def _signed(value: float | None, fmt: str = "{:+.3f}") -> str:
    return "-" if value is None else fmt.format(value)


def proposer_markdown(records: Iterable[dict[str, Any]], title: str = "proposer") -> list[str]:
    """:func:`proposer_rows` as a markdown table (one line per row)."""
    return rows_markdown(proposer_rows(records), title)


def rows_markdown(rows: list[dict[str, Any]], title: str = "proposer") -> list[str]:
    lines = [
        f"| {title} | transitions | tries | parse rate | maps to agents | accepted (of tries) "
        "| transitions improved | accepted per round | same action | reward change (accepted) "
        "| cost change (accepted) | s per try | LLM s per answer |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        label = row["proposer"] + (" (shadow)" if row["shadow"] else "")
        if row["samples"] and row["samples"] > 1:
            label += f", best of {row['samples']}"
        llm = row["llm_seconds_per_answer"]
        lines.append(
            f"| {label} | {row['transitions']} | {row['tries']} | {100 * row['parse_rate']:.0f} % "
            f"| {100 * row['mapping_rate']:.0f} % | {row['accepted']} ({100 * row['acceptance_rate']:.1f} %) "
            f"| {100 * row['improved_transitions']:.0f} % | {row['accepted_per_round']:.2f} "
            f"| {100 * row['same_action_rate']:.0f} % | {_signed(row['reward_change'])} "
            f"| {_signed(row['cost_change'], '{:+.4f}')} | {row['seconds_per_try']:.2f} "
            f"| {'-' if llm is None else f'{llm:.2f}'} |"
        )
    return lines
