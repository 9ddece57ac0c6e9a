"""Rebuild the per-substation action sets of a grid (named or a dataset path).

    python scripts/build_action_sets.py --env ieee36 [--states 3] [--keep-all-below 128]
        [--max-configs 64] [--workers 2] [--out magrid/data/actions_ieee36.npz]

Small substations keep every configuration; larger ones are reduced by simulation in stressed states
of the training episodes (see magrid/grid/action_builder.py).  The named grids' sets are shipped in
magrid/data, so this only needs running for a new grid or new settings.
"""

from __future__ import annotations

import argparse
import time

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from magrid.errors import run_script
from magrid.grid.action_builder import find_stressed_states, reduce_action_sets
from magrid.grid.actions import ActionSets, shipped_path
from magrid.grid.datasets import resolve_unbuilt
from magrid.grid.make import make_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--states", type=int, default=3, help="stressed states to simulate in")
    parser.add_argument("--keep-all-below", type=int, default=128)
    parser.add_argument("--max-configs", type=int, default=64)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    console = Console()
    grid = resolve_unbuilt(args.env)  # no first-use build of a dataset path: this is the build
    env = make_env(grid)
    t0 = time.time()
    full = ActionSets.enumerate_all(env, grid.name)
    console.print(
        f"{grid.name}: {full.total_configs} configurations over {len(full.subs)} substations "
        f"({time.time() - t0:.1f}s to enumerate)"
    )
    states = find_stressed_states(grid, env, args.states)
    for s in states:
        console.print(f"  stressed state: {s.spec.label} seed {s.seed} step {s.step} max rho {s.max_rho:.3f}")
    big = {s: len(a.configs) for s, a in full.subs.items() if len(a.configs) > args.keep_all_below}
    total = sum(big.values()) * len(states)
    columns = [
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.0f}/{task.total:.0f}"),
        TextColumn("{task.fields[rate]}"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
    ]
    with Progress(*columns, console=console) as progress:
        task = progress.add_task("simulating candidates", total=total, rate="")
        start = time.time()

        def tick(sub_id: int, n: int) -> None:
            progress.advance(task, n)
            done = progress.tasks[0].completed
            progress.update(task, rate=f"{done / max(time.time() - start, 1e-9):.0f} sims/s")

        reduced = reduce_action_sets(
            grid,
            full,
            states,
            keep_all_below=args.keep_all_below,
            max_configs=args.max_configs,
            workers=args.workers,
            progress=tick,
        )
    out = reduced.save(args.out or shipped_path(grid.action_sets or grid.name))
    console.print(
        f"{grid.name}: kept {reduced.total_configs} configurations "
        f"(reduced subs: {reduced.meta['reduced']}) -> {out}"
    )


if __name__ == "__main__":
    run_script(main)
