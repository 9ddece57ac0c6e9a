"""``magrid envs``, ``magrid actions build`` and ``magrid calibrate``: what magrid knows of a grid,
and building a dataset path's action sets and voltage band.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from magrid.cli.console import print_table
from magrid.cli.flags import (
    SPLIT_HELP,
    Parser,
    build_flags,
    build_settings,
    field_help,
    positive_int,
    resolve_env,
    unresolved,
)
from magrid.errors import MagridInputError


def add_envs(sub: Any) -> None:
    envs = sub.add_parser("envs", help="list the grids magrid knows, with their sizes and action sets")
    envs.add_argument("--json", action="store_true", help="print JSON instead of a table")
    envs.add_argument(
        "--env", default=None, metavar="PATH", help="show what a Grid2Op dataset path resolves to instead"
    )
    envs.add_argument("--split", default=None, metavar="FILE", help=SPLIT_HELP)


def add_actions(sub: Any) -> None:
    ac = sub.add_parser("actions", help="per-substation action sets: build them for a grid (docs/actions.md)")
    ac_sub = ac.add_subparsers(dest="actions_command", required=True, parser_class=Parser)
    ab = ac_sub.add_parser(
        "build",
        help="rebuild reduced action sets from stressed training states (an unknown dataset path: its cache)",
    )
    ab.add_argument("--env", required=True, help="grid name or Grid2Op dataset path")
    ab.add_argument("--split", default=None, metavar="FILE", help=SPLIT_HELP)
    ab.add_argument(
        "--out", default=None, metavar="FILE", help="write here (needed for a named grid's network)"
    )
    build_flags(ab)


def add_calibrate(sub: Any) -> None:
    ca = sub.add_parser(
        "calibrate",
        help="voltage band from do-nothing, and whether safe mode reconnects lines (its checked "
        "reconnections against doing nothing), on the training split (an unknown dataset path: its cache)",
    )
    ca.add_argument("--env", required=True, help="grid name or Grid2Op dataset path")
    ca.add_argument("--split", default=None, metavar="FILE", help=SPLIT_HELP)
    from magrid.config import DatasetBuildConfig, dataset_build_defaults

    def helped(name: str) -> str:
        return field_help(DatasetBuildConfig, name, dataset_build_defaults())

    ca.add_argument("--target", type=float, default=None, help=helped("target"))
    ca.add_argument("--chronics", type=positive_int("--chronics"), default=None, help=helped("chronics"))
    ca.add_argument("--seeds", type=positive_int("--seeds"), default=None, help=helped("seeds"))
    ca.add_argument(
        "--reconnect-episodes",
        type=positive_int("--reconnect-episodes"),
        default=None,
        help=helped("reconnect_episodes"),
    )


def cmd_envs(args: argparse.Namespace) -> int:
    from magrid.grid.info import grid_facts, grid_table

    if args.env is not None:
        return _show_resolved(grid_facts(resolve_env(args.env, args.split)), args.json)
    rows = grid_table()
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    from rich.table import Table

    table = Table(title="grids magrid knows (any Grid2Op dataset path works too)")
    for column in (
        "grid",
        "dataset",
        "subs",
        "lines",
        "gens",
        "loads",
        "storage",
        "scenarios",
        "episode length",
        "train/eval episodes",
        "agents",
        "actions",
        "voltage band pu",
    ):
        table.add_column(column)
    for r in rows:
        table.add_row(
            r["grid"],
            r["dataset"],
            str(r["substations"]),
            str(r["lines"]),
            str(r["generators"]),
            str(r["loads"]),
            str(r["storage"]),
            str(r["scenarios"]),
            str(r["episode_length"]),
            f"{r['train_episodes']}/{r['eval_episodes']}",
            str(r["agents"]),
            f"{r['actions']} (of {r['all_configurations']})",
            r["voltage_band"],
        )
    print_table(table)
    return 0


def _show_resolved(facts: dict[str, Any], as_json: bool) -> int:
    """``magrid envs --env PATH``: which network a path is, and what it gets (and from where)."""
    if as_json:
        print(json.dumps(facts, indent=2))
        return 0
    keys = (
        "grid",
        "dataset",
        "fingerprint",
        "recognised",
        "action_sets",
        "substations",
        "lines",
        "scenarios",
        "episode_length",
        "split",
        "train_episodes",
        "eval_episodes",
        "agents",
        "actions",
        "all_configurations",
        "voltage_band",
        "danger_rho",
        "reconnect",
    )
    width = max(len(k) for k in keys)
    for key in keys:
        print(f"{key:<{width}}  {facts.get(key)}")
    return 0


def cmd_actions(args: argparse.Namespace) -> int:
    import time

    from magrid.grid import datasets
    from magrid.grid.make import chronic_names, make_env

    grid = unresolved(args)
    settings = build_settings(args)
    unknown = grid.fingerprint is not None and grid.recognised is None
    if args.out is None and not unknown:
        raise MagridInputError(
            f"--env {args.env}: the network of {grid.recognised or grid.name} has shipped action sets; give "
            "--out FILE to build others (and pass them with --action-sets)"
        )
    out = Path(args.out) if args.out else datasets.assets_folder(grid) / datasets.ACTIONS_FILE
    t0 = time.time()
    env = make_env(grid)
    sets = datasets.build_action_sets(grid, env, settings, chronic_names(env))
    env.close()
    sets.save(out)
    datasets.forget()
    reduced = sets.meta.get("reduced", {})
    print(
        f"{args.env}: {sets.total_configs} configurations kept over {len(sets.subs)} substations (of "
        f"{sets.meta.get('all_configurations')}); reduced: "
        + (", ".join(f"sub {s} {r['from']} -> {r['to']}" for s, r in reduced.items()) or "none")
        + f"; built in {time.time() - t0:.1f} s -> {out}"
    )
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    import time

    from magrid.grid import datasets
    from magrid.grid.make import chronic_names, make_env

    grid = unresolved(args)
    settings = build_settings(args)
    t0 = time.time()
    env = make_env(grid)
    chronics = chronic_names(env)
    band, info = datasets.calibrate(grid, env, settings, chronics)
    reconnect, played = datasets.decide_reconnect(grid, env, settings, chronics)
    env.close()
    current = grid.voltage_band
    print(
        f"{args.env}: {info['steps']} do-nothing steps on the training split; band in force "
        f"{current.low:.3f}-{current.high:.3f} pu: {info['current_band_violation_pct']:.2f} % of steps "
        f"violate; calibrated {band.low:.3f}-{band.high:.3f} pu: {info['do_nothing_violation_pct']:.2f} %"
    )
    print(
        f"{args.env}: safe mode {'reconnects lines' if reconnect else 'leaves cut lines out'} (with "
        f"its checked reconnections {played['survival_reconnect']:.1f} steps, doing nothing "
        f"{played['survival_do_nothing']:.1f}, over {len(played['episodes']) * played['seeds']} training "
        f"episodes; in force: {'reconnects' if grid.reconnect else 'leaves them out'})"
    )
    if grid.fingerprint is not None and grid.recognised is None:
        folder = datasets.assets_folder(grid)
        path = datasets.write_band(folder, band, info)
        datasets.write_safe_mode(folder, reconnect, played)
        datasets.forget()
        print(f"calibrated in {time.time() - t0:.1f} s -> {path}, {folder / datasets.SAFE_MODE_FILE}")
    else:
        print(
            f"calibrated in {time.time() - t0:.1f} s; the band and safe mode of "
            f"{grid.recognised or grid.name} live in configs/grids.yaml (voltage_band, reconnect): edit "
            "them there to use these"
        )
    return 0
