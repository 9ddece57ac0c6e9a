"""Replays committed held-out evaluations on today's code and checks them step for step: the action,
the reward, max rho, the costs and the game over of every step equal the committed ``steps.csv``
(decision times aside), so a change to the look-ahead changed no decision.  Run from the repository
root after the ``parts-*`` experiments (their folders hold the evaluations):

    python docs/results/direct-lookahead/replay.py EVAL_FOLDER [--episodes N]

EVAL_FOLDER is one agent's (and one seed's) evaluation folder, for example
``experiments/parts-ieee36-neurips/pure/eval/greedy`` or
``experiments/parts-ieee36-neurips/shielded/eval/safety-sac+teacher+shield16/seed-0``; its
``results.json`` says the grid, the acting options and, for a trained run, the agent's run folder.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

from magrid.config import PolicyOptions
from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import episode_plan

COMPARED = ("reward", "max_rho", "cost_voltage", "cost_overload", "cost", "game_over", "action", "subs")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--episodes", type=int, default=None, help="the first N episodes only")
    args = parser.parse_args()
    results = json.loads((args.folder / "results.json").read_text())
    grid = resolve_grid(results["grid"])
    runner = EpisodeRunner(grid, policy=PolicyOptions(**(results.get("policy") or {})))
    agent = results["agent"]
    with open(args.folder / "steps.csv", newline="") as f:
        committed: dict[tuple[str, int], list[dict[str, str]]] = {}
        for row in csv.DictReader(f):
            committed.setdefault((row["scenario"], int(row["seed"])), []).append(row)
    episodes = results["episodes"][: args.episodes] if args.episodes else results["episodes"]
    plan = episode_plan(grid, runner.env, len(results["episodes"]), 0)[: len(episodes)]
    steps = 0
    t0 = time.perf_counter()
    for (spec, seed), recorded in zip(plan, episodes, strict=True):
        played = runner.play(agent, spec, seed)
        assert (played.scenario, played.seed) == (recorded["scenario"], recorded["seed"]), "episode order"
        rows = committed[(played.scenario, played.seed)]
        assert len(played.steps) == len(rows), (
            f"{played.scenario}: {len(played.steps)} steps, not {len(rows)}"
        )
        for new, old in zip(played.steps, rows, strict=True):
            for name in COMPARED:
                assert str(new[name]) == old[name], (
                    f"{played.scenario} step {old['step']} {name}: {new[name]!r} != {old[name]!r}"
                )
        steps += len(rows)
        print(f"{played.scenario} seed {played.seed}: {len(rows)} steps equal", flush=True)
    seconds = time.perf_counter() - t0
    print(f"{args.folder}: {len(episodes)} episodes, {steps} steps equal step for step ({seconds:.0f} s)")


if __name__ == "__main__":
    main()
