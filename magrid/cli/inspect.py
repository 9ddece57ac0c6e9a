"""``magrid inspect-policy`` and ``magrid inspect``: a trained run substation by substation, and
its refinements try by try.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from magrid.cli.console import print_table, say
from magrid.cli.flags import (
    checkpoint_flag,
    integer,
    positive_int,
)
from magrid.errors import MagridInputError


def add_inspect_policy(sub: Any) -> None:
    ip = sub.add_parser("inspect-policy", help="per-substation inspection of a trained run")
    ip.add_argument("run", help="run folder (runs/<method>-<grid>/seed-...)")
    ip.add_argument("--sub", type=integer("--sub"), default=None, help="one substation in detail")
    ip.add_argument("--episodes", type=positive_int("--episodes"), default=1)
    ip.add_argument("--seed", type=integer("--seed"), default=0)
    ip.add_argument("--max-steps", type=positive_int("--max-steps"), default=None)
    ip.add_argument(
        "--state",
        type=integer("--state"),
        default=None,
        help="index of one decision state: every agent's proposal and the coordinator's choice",
    )
    checkpoint_flag(ip)
    ip.add_argument("--out", default=None, help="folder for policy.json and PNGs (default RUN/inspect)")
    ip.add_argument("--json", action="store_true", help="print the report (policy.json) instead of tables")


def add_inspect(sub: Any) -> None:
    ins = sub.add_parser("inspect", help="walk through a run's refinements: prompt, answer, verdict, grid")
    ins.add_argument("run", help="run folder of an ours / ace / ace-safety / pgrl run")
    ins.add_argument(
        "--try", dest="try_index", type=integer("--try"), default=None, help="one try in full (its index)"
    )
    ins.add_argument("--verdict", choices=["accepted", "rejected", "failed"], default=None, help="only these")
    ins.add_argument("--examples", type=positive_int("--examples"), default=6, help="examples in the report")
    ins.add_argument("--out", default=None, help="folder for refinements.md and PNGs (default RUN/inspect)")
    ins.add_argument("--json", action="store_true", help="print the summary and the tries as JSON")


def cmd_inspect_policy(args: argparse.Namespace) -> int:

    from rich.table import Table

    from magrid.inspect.policy import collect, write_report
    from magrid.io import check_output_dir
    from magrid.runs.rundir import RunDir

    RunDir(args.run).check(f"inspect-policy {args.run}")  # config and checkpoint, one line if bad
    out = check_output_dir(args.out or Path(args.run) / "inspect", "--out")

    def show(episode: int, episodes: int, step: int, decisions: int) -> None:
        say(
            f"inspect-policy: episode {episode}/{episodes}, grid step {step}, {decisions} decisions in danger"
        )

    inspection, agent = collect(args.run, args.episodes, args.seed, args.max_steps, args.checkpoint, show)
    report = write_report(inspection, agent, out, args.sub, args.state)
    if args.json:
        print(json.dumps(report, indent=2, default=str))
        return 0
    table = Table(title=f"{report['grid']}: {report['decisions']} decisions in danger")
    for column in (
        "agent",
        "proposed a change",
        "ran",
        "mean entropy",
        "preferred configuration",
        "Q_r",
        "Q_c",
    ):
        table.add_column(column)
    rows = report["agents"] if args.sub is None else [report["sub"]]
    for r in sorted(rows, key=lambda r: -r["proposed_change"])[:25]:
        best = r["preferred"][0] if r["preferred"] else None
        table.add_row(
            f"sub_{r['sub']}",
            f"{r['proposed_change']} ({100 * r['proposal_rate']:.0f} %)",
            str(r["ran"]),
            f"{r['mean_entropy']:.2f}",
            best["description"] if best else "keep",
            f"{best['q_reward']:.2f}" if best else "",
            f"{best['q_safety']:.3f}" if best else "",
        )
    print_table(table)
    if "state" in report:
        st = report["state"]
        t2 = Table(title=f"decision {args.state}: step {st['step']}, max rho {st['max_rho']:.3f}")
        for column in ("agent", "proposal", "p", "Q_r", "Q_c", "ran"):
            t2.add_column(column)
        for p in sorted(st["proposals"], key=lambda p: -p["q_reward"]):
            t2.add_row(
                f"sub_{p['sub']}",
                p["description"],
                f"{p['probability']:.2f}",
                f"{p['q_reward']:.2f}",
                f"{p['q_safety']:.3f}",
                "yes" if p["ran"] else "",
            )
        print_table(t2)
        if "keep_forecast" in st:
            t3 = Table(title="the run's forecast if nothing is done: the most loaded lines")
            for column in ("line", "rho now", "rho forecast"):
                t3.add_column(column)
            for line in st["keep_forecast"]:
                t3.add_row(
                    f"{line['line']} {line['name']}", f"{line['rho_now']:.3f}", f"{line['rho_forecast']:.3f}"
                )
            print_table(t3)
    print(
        f"written: {out}/policy.json, {out}/activity.png"
        + (f", {out}/sub_{args.sub}.png" if args.sub is not None else "")
    )
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from magrid.inspect.refinements import describe, load_records, summary, write_report
    from magrid.io import check_output_dir

    records = load_records(args.run)
    if args.out is not None:
        check_output_dir(args.out, "--out")
    console = Console()
    if args.try_index is not None:
        chosen = [r for r in records if r["index"] == args.try_index]
        if not chosen:
            raise MagridInputError(f"--try {args.try_index}: no such try; valid: 0..{len(records) - 1}")
        console.print(describe(chosen[0]), markup=False, highlight=False)
        return 0
    shown = [r for r in records if args.verdict is None or r["verdict"] == args.verdict]
    s = summary(records)
    if args.json:
        print(json.dumps({"summary": s, "tries": shown}, indent=2, default=str))
        return 0
    listed = shown[-40:]
    which = f"; tries {listed[0]['index']}-{listed[-1]['index']} shown" if len(listed) < len(shown) else ""
    table = Table(
        title=f"{s['transitions']} transitions, {s['tries']} tries: {s['accepted']} accepted, "
        f"{s['rejected']} rejected, {s['failed']} failed; parse rate {100 * s['parse_rate']:.0f} %{which}"
    )
    for column in ("try", "ep", "step", "k", "agents' action", "proposed", "agents", "verdict", "reason"):
        table.add_column(column, overflow="fold")
    for r in listed:
        table.add_row(
            str(r["index"]),
            str(r["episode"]),
            str(r["grid_step"]),
            str(r["attempt"]),
            str(r["original"] or "keep"),
            str(r.get("changes") or "{}"),
            str(r.get("executed") or ""),
            r["verdict"],
            r["reason"][:70],
        )
    print_table(table)
    from magrid.llm.audit import proposer_markdown

    print("\n" + "\n".join(proposer_markdown(records)))  # each proposer on the same transitions
    path = write_report(args.run, args.out, args.examples)
    print(f"written: {path} (with PNGs); one try in full: magrid inspect {args.run} --try N")
    return 0
