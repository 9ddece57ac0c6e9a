"""``magrid evaluate`` and ``magrid export``: agents on a grid's held-out episodes; a run as an
L2RPN submission.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from magrid.cli.console import fit_line, plain, print_table, say
from magrid.cli.flags import (
    SPLIT_HELP,
    checkpoint_flag,
    integer,
    nonnegative_int,
    positive_int,
    resolve_env,
    set_flag,
    with_overrides,
)
from magrid.errors import MagridInputError


def add_evaluate(sub: Any) -> None:
    ev = sub.add_parser("evaluate", help="evaluate agents on a grid's evaluation episodes")
    ev.add_argument("--env", required=True, help="grid name (see `magrid envs`) or a Grid2Op dataset path")
    ev.add_argument(
        "--agent", required=True, help="agent, or a comma-separated list: do-nothing, reconnect, greedy, pgrl"
    )
    ev.add_argument(
        "--episodes",
        type=positive_int("--episodes"),
        default=3,
        help="number of episodes; episode i plays eval episode i mod n with seed S+i",
    )
    ev.add_argument("--seed", type=integer("--seed"), default=0, help="base seed")
    ev.add_argument("--workers", type=positive_int("--workers"), default=1, help="parallel processes")
    ev.add_argument("--backend", choices=["lightsim2grid", "pandapower"], default="lightsim2grid")
    ev.add_argument(
        "--max-steps",
        type=positive_int("--max-steps"),
        default=None,
        help="cut every episode to at most this many steps",
    )
    ev.add_argument("--split", default=None, metavar="FILE", help=SPLIT_HELP)
    ev.add_argument(
        "--action-sets",
        default=None,
        metavar="FILE",
        help="action sets (.npz of scripts/build_action_sets.py) instead of the shipped ones",
    )
    ev.add_argument(
        "--out",
        default=None,
        help="folder for metrics.md, results.json and steps.csv (on Ctrl-C: the finished episodes)",
    )
    ev.add_argument(
        "--save-episodes",
        default=None,
        metavar="DIR",
        help="also save every episode in grid2op's format (EpisodeData: DIR/<agent>/<episode>)",
    )
    checkpoint_flag(ev, default=None)
    ev.add_argument(
        "--acting",
        default=None,
        metavar="DIR",
        help="trained runs act with the options a magrid choose folder chose on training episodes (its "
        "choice.yaml); --checkpoint, --shield and --set given here still override them",
    )
    ev.add_argument(
        "--shield",
        type=nonnegative_int("--shield"),
        default=None,
        help="trained runs: simulate keep and the K best joint candidates in danger before one runs "
        "(default: the run's own K; 0: the pure policy)",
    )
    ev.add_argument("--json", action="store_true", help="print the results as JSON to stdout")
    set_flag(ev, "checkpoint=best")
    ev.add_argument(
        "--score",
        choices=["l2rpn"],
        default=None,
        help="also the official L2RPN score of the grid's competition (grid2op.utils; see docs/l2rpn.md)",
    )


def add_export(sub: Any) -> None:
    xp = sub.add_parser("export", help="a trained run as an L2RPN submission folder (make_agent(env, path))")
    xp.add_argument("run", help="run folder")
    checkpoint_flag(xp)
    xp.add_argument("out", help="new folder for the submission")


def cmd_evaluate(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from magrid.config import EvalConfig, validated
    from magrid.evaluation.runner import EvaluationInterrupted, evaluate, validate_agents
    from magrid.io import check_output_dir

    # fail fast on bad input, before any progress bar or worker starts and before any episode runs
    agents = validate_agents(args.agent.split(","))
    grid = resolve_env(args.env, args.split)
    for folder, flag in ((args.out, "--out"), (args.save_episodes, "--save-episodes")):
        if folder is not None:
            check_output_dir(folder, flag)
    if args.score == "l2rpn":
        from magrid.evaluation.scores import score_class

        score_class(grid.dataset)
    if args.action_sets:
        from magrid.grid.actions import ActionSets
        from magrid.grid.make import make_env

        ActionSets.load(args.action_sets, make_env(grid))
    chosen: dict[str, Any] = {}
    if args.acting:
        from magrid.experiments.choose import load_choice

        choice = load_choice(args.acting)
        if not _same_grid(choice["grid"], args.env):
            raise MagridInputError(
                f"--acting {args.acting}: chosen on {choice['grid']}, not {args.env}; choose on this grid "
                "(magrid choose --env ...)"
            )
        chosen = {**choice["chosen"], "acting": str(Path(args.acting).expanduser().resolve())}
        trained = {_where(a) for a in agents if Path(a).expanduser().exists()}
        others = trained - {_where(a) for a in choice["agents"]}
        cut = f", cut to {choice['max_steps']} steps" if choice.get("max_steps") else ""
        say(
            f"acting as {args.acting} chose on {choice['episodes']} training episodes{cut}: "
            f"{choice['chosen_label']}"
            + (f" ({len(others)} of these runs were not among those it chose for)" if others else "")
        )
    given = {"shield": args.shield, "checkpoint": args.checkpoint}
    config = validated(
        EvalConfig,
        {
            **chosen,
            **{k: v for k, v in given.items() if v is not None},
            "grid": args.env,
            "agents": agents,
            "episodes": args.episodes,
            "seed": args.seed,
            "workers": args.workers,
            "backend": args.backend,
            "out": args.out,
            "max_steps": args.max_steps,
            "action_sets": args.action_sets,
            "save_episodes": args.save_episodes,
        },
        "evaluate",
    )
    config = with_overrides(EvalConfig, config, args.set)
    if config.acting != chosen.get("acting"):  # a record of where the options came from, not an option
        raise MagridInputError(
            "--set acting: not settable; --acting DIR names a magrid choose folder and plays its choice"
        )
    console = Console(stderr=True)
    total = len(agents) * config.played_episodes()  # episode_indices may pick a few of --episodes

    def line(result: Any) -> str:
        m = result.metrics
        end = f", game over ({result.game_over_reason.split(':')[0]})" if result.game_over else ""
        return (
            f"{result.agent} {result.scenario} seed {result.seed}: "
            f"{m['survival_steps']}/{m['episode_length']} steps{end}"
        )

    try:
        if console.is_terminal:
            description = f"evaluating on {grid.name}"
            columns = [
                TextColumn("{task.description}"),
                BarColumn(bar_width=20),
                MofNCompleteColumn(),
                TextColumn("{task.fields[last]}"),
                TimeRemainingColumn(),
            ]
            reserved = len(description) + 20 + 2 * len(str(total)) + 1 + 8 + 4  # bar, M/N, time, gaps
            with Progress(*columns, console=console, transient=args.json) as progress:
                task = progress.add_task(description, total=total, last="")

                def done(result: Any) -> None:
                    progress.update(task, advance=1, last=fit_line(line(result), console, reserved))

                summary = evaluate(config, on_episode=done)
        else:  # a log: one plain line per finished episode, nothing redrawn, nothing cut
            count = 0

            def done(result: Any) -> None:
                nonlocal count
                count += 1
                say(f"episode {count}/{total}: {line(result)}")

            say(f"evaluating {total} episodes on {grid.name}")
            summary = evaluate(config, on_episode=done)
    except EvaluationInterrupted as stop:
        return _evaluation_interrupted(stop, args)
    if args.score == "l2rpn":
        from magrid.evaluation.scores import l2rpn_scores

        say("computing the L2RPN score (grid2op.utils: baselines first, then each agent)")
        from magrid.evaluation.runner import policy_options

        options = policy_options(config)  # the agents as they acted above
        scores = l2rpn_scores(args.env, agents, args.episodes, args.seed, options, args.action_sets)
        summary["l2rpn_score"] = scores
        for agent, block in summary["results"].items():
            block["mean"]["l2rpn_score"] = scores[agent]["score"]
        if args.out:
            from magrid.io import atomic_write_text

            atomic_write_text(Path(args.out) / "results.json", json.dumps(summary, indent=2))
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print_table(_results_table(summary))
    if "l2rpn_score" in summary:
        for agent, block in summary["l2rpn_score"].items():
            print(
                f"L2RPN score ({block['scorer']}) {agent}: {block['score']:.2f} "
                f"(per scenario {', '.join(f'{s:.1f}' for s in block['per_scenario'])}; "
                f"survived {block['survived']} of {block['total']})"
            )
        first = next(iter(summary["l2rpn_score"].values()))
        print(f"L2RPN score episodes: {first['episodes']}")
    if args.out:
        print(f"written: {args.out}/metrics.md, results.json, steps.csv")
    if args.save_episodes:
        print(f"episodes (grid2op EpisodeData): {args.save_episodes}/<agent>/<episode>")
    return 0


def _where(path: str) -> str:
    return str(Path(path).expanduser().resolve())


def _same_grid(chosen_on: str, env: str) -> bool:
    """A grid name, or the same dataset folder however it is spelled."""
    return chosen_on == env or (Path(chosen_on).expanduser().exists() and _where(chosen_on) == _where(env))


def _evaluation_interrupted(stop: Any, args: argparse.Namespace) -> int:
    """Ctrl-C during ``evaluate``: show the finished episodes and say where they are."""
    if stop.summary is not None:
        if args.json:
            print(json.dumps(stop.summary, indent=2))
        else:
            print_table(_results_table(stop.summary))
    where = (
        f"written to {stop.written}/ (results.json, metrics.md, steps.csv; marked interrupted)"
        if stop.written
        else ("not written (give --out DIR to keep them)" if stop.finished else "nothing to write")
    )
    say(f"interrupted after {stop.finished} of {stop.planned} episodes: the finished ones are {where}")
    return 130


def _results_table(summary: dict[str, Any]) -> Any:
    from rich.table import Table

    table = Table(title=f"{summary['grid']}: evaluation episodes (mean over episodes in bold)")
    for column in (
        "agent",
        "episode",
        "seed",
        "survival/length",
        "reward",
        "overload %",
        "voltage %",
        "SafetyCost",
        "ms/step",
    ):
        table.add_column(
            column, justify="left" if column in ("agent", "episode") else "right", overflow="fold"
        )

    def cells(e: dict[str, Any]) -> list[str]:
        return [
            f"{e['survival_steps']:.0f}/{e['episode_length']:.0f}",
            f"{e['reward']:.1f}",
            f"{e['overload_rate']:.2f}",
            f"{e['voltage_violation_rate']:.2f}",
            f"{e['safety_cost']:.3f}",
            f"{e['decision_ms']:.2f}",
        ]

    for agent, block in summary["results"].items():
        for e in block["episodes"]:
            table.add_row(agent, e["scenario"], str(e["seed"]), *cells(e))
        table.add_row(
            f"[b]{agent}[/b]",
            "[b]mean[/b]",
            "",
            *(f"[b]{c}[/b]" for c in cells(block["mean"])),
            end_section=True,
        )
    # on a narrow terminal the headers wrap, never the values ("do-not/hing" read as two rows)
    for column in table.columns:
        column.min_width = max((len(plain(c)) for c in column._cells), default=0)
    return table


def cmd_export(args: argparse.Namespace) -> int:
    from magrid.runs.export import export_run

    out = export_run(args.run, args.out, args.checkpoint)
    print(f"submission folder: {out} (make_agent(env, path) in __init__.py; needs magrid installed)")
    return 0
