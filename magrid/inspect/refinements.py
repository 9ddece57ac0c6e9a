"""Transition-level inspection of a run's refinements (``magrid inspect RUN``).

Reads ``refinements.jsonl`` (one line per try, written by :mod:`magrid.llm.refiner`) and shows what
the paper's transition-level inspection shows: for each refined transition the prompt, the LLM's
answer, the parsed changes, the agents they mapped to, the verdict and its reason, the reward and
cost before and after; and a picture of the grid before and after (lines coloured by loading,
overloaded ones in red; the substations that changed marked).
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from magrid.config import METHODS
from magrid.errors import MagridInputError
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env
from magrid.grid.render import draw_grid, save_figure
from magrid.llm.audit import main_records, proposer_markdown, proposer_rows
from magrid.llm.refiner import AUDIT_FILE, SAME_ACTION
from magrid.runs.rundir import RunDir


def load_records(run_dir: str | Path) -> list[dict[str, Any]]:
    run = RunDir(run_dir)
    path = run.refinements_file
    if not run.config_file.exists():
        raise MagridInputError(f"{run_dir}: not a magrid run folder (no config.yaml)")
    if not path.exists():
        config = run.raw_config()
        method = config.get("method", "?")
        if method in METHODS and METHODS[method].refiner is not None:
            decisions = (run.summary() or {}).get("decisions", "?")
            every = (config.get("refine") or {}).get("every", "?")
            raise MagridInputError(
                f"{run_dir}: no refinement round yet: a {method} run refines every {every} decision steps "
                f"and this one made {decisions} (train longer, or a smaller --refine-every)"
            )
        raise MagridInputError(
            f"{run_dir}: no {AUDIT_FILE}; {method} does not refine transitions "
            "(ours, ace, ace-safety and pgrl do)"
        )
    records = []
    for number, line in enumerate(path.read_text().splitlines()):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:  # a line cut by a crash: the others still count
            continue
        records[-1]["index"] = number
    return records


def summary(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The run's own tries; ``proposers``: one row per proposer, its shadows' included (refine.shadow)."""
    everything, records = records, main_records(records)
    tries = len(records)
    verdicts = Counter(r["verdict"] for r in records)
    calls = [r for r in records if "latency_s" in r and not r.get("cached")]
    return {
        "tries": tries,
        "transitions": len({r["serial"] for r in records}),
        "accepted": verdicts.get("accepted", 0),
        "rejected": verdicts.get("rejected", 0),
        "failed": verdicts.get("failed", 0),
        "parse_rate": (tries - verdicts.get("failed", 0)) / max(tries, 1),
        # proposals that became a legal joint action (simulated, or equal to what the agents did)
        "mapped": sum(1 for r in records if "reward_after" in r or r["reason"] == SAME_ACTION),
        "llm_calls": len(calls),
        "cached": sum(1 for r in records if r.get("cached")),
        "mean_latency_s": float(np.mean([r["latency_s"] for r in calls])) if calls else 0.0,
        "top_reasons": Counter(
            _reason_kind(r["reason"]) for r in records if r["verdict"] != "accepted"
        ).most_common(6),
        "proposers": proposer_rows(everything),
    }


def _reason_kind(reason: str) -> str:
    return reason.split(":")[0].split(" reward")[0][:60]


def draw_refinement(record: dict[str, Any], cls: Any, layout: dict | None, path: Path) -> Path:
    """Before / after pictures of one try: the stored state, what the agents' action led to, and
    what the proposal led to."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("stored state s_t", record["rho_state"])]
    if record.get("rho_original_after"):
        panels.append(("after the agents' action", record["rho_original_after"]))
    if record.get("rho_after"):
        panels.append((f"after the proposal ({record['verdict']})", record["rho_after"]))
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 4.2))
    axes = np.atleast_1d(axes)
    touched = np.zeros(cls.n_sub)
    for s in record.get("crucial_subs", []):
        touched[int(s)] = 0.5
    for key in record.get("executed", {}):
        touched[int(key.split("_")[1])] = 1.0
    for ax, (title, rho) in zip(axes, panels, strict=True):
        rho = np.asarray(rho, dtype=float)
        draw_grid(cls, layout, ax, touched, rho, node_label="", cmap="Greys", highlight_lines=rho > 1.0)
        ax.set_title(f"{title}\nmax rho {rho.max():.2f}, {int(np.sum(rho > 1))} over limit", fontsize=9)
    fig.suptitle(
        f"episode {record['episode']} step {record['grid_step']}, try {record['attempt']}: "
        f"{record['verdict']} - {record['reason'][:90]}",
        fontsize=9,
    )
    return save_figure(fig, path)


def describe(record: dict[str, Any]) -> str:
    """One try in full, as markdown."""
    after = (
        f"{record['reward_after']:.3f} / cost {record['cost_after']:.4f}"
        if "reward_after" in record
        else "not simulated"
    )
    lines = [
        f"### Try {record['index']}: episode {record['episode']}, grid step {record['grid_step']}, "
        f"attempt {record['attempt']} ({record['source']}"
        + (", shadow: not appended)" if record.get("shadow") else ")"),
        "",
        f"- agents' action: {record['original'] or 'keep'} = changes {record['original_changes'] or '{}'}",
        f"- proposed changes: {record.get('changes') or '{}'}; mapped to agents: {record.get('agents', {})}",
        f"- dropped: {record.get('dropped') or 'none'}; refused: {record.get('refused') or 'none'}",
        f"- executed: {record.get('executed', {})}",
        f"- reward per step before {record['reward_before']:.3f} / cost {record['cost_before']:.4f};"
        f" after {after}",
        f"- verdict: **{record['verdict']}** - {record['reason']}",
    ]
    if "latency_s" in record:
        lines.append(
            f"- LLM: {record['latency_s']:.2f} s, {record['prompt_tokens']} prompt + "
            f"{record['new_tokens']} new tokens" + (" (cached)" if record.get("cached") else "")
        )
    if record.get("prompt") and record["source"] == "llm":
        lines += ["", "<details><summary>prompt</summary>", "", "```", record["prompt"], "```", "</details>"]
    if "answer" in record:
        lines += ["", "Answer:", "", "```", record["answer"] or "(empty)", "```"]
    return "\n".join(lines)


def write_report(run_dir: str | Path, out: str | Path | None = None, examples: int = 6) -> Path:
    """``inspect/refinements.md`` with the summary, and examples (accepted first) with pictures."""
    run_dir = Path(run_dir)
    records = load_records(run_dir)
    out = Path(out) if out else run_dir / "inspect"
    out.mkdir(parents=True, exist_ok=True)
    env = make_env(resolve_grid(RunDir(run_dir).raw_config()["grid"]))
    cls, layout = type(env), env.grid_layout
    s = summary(records)
    lines = [
        f"# Refinements of {run_dir}",
        "",
        f"{s['transitions']} transitions examined in {s['tries']} tries: {s['accepted']} accepted, "
        f"{s['rejected']} rejected, {s['failed']} failed (no usable answer). "
        f"Parse rate {100 * s['parse_rate']:.0f} %; {s['llm_calls']} LLM calls "
        f"({s['cached']} answers from the cache), {s['mean_latency_s']:.2f} s each.",
        "",
        "| reason (not accepted) | tries |",
        "|---|---|",
        *[f"| {reason} | {n} |" for reason, n in s["top_reasons"]],
        "",
        "## Proposers on the same transitions",
        "",
        *proposer_markdown(records),
        "",
    ]
    chosen = sorted(records, key=lambda r: (r["verdict"] != "accepted", r["index"]))[:examples]
    for record in chosen:
        picture = draw_refinement(record, cls, layout, out / f"refinement_{record['index']}.png")
        lines += [describe(record), "", f"![try {record['index']}]({picture.name})", ""]
    env.close()
    path = out / "refinements.md"
    path.write_text("\n".join(lines))
    return path
