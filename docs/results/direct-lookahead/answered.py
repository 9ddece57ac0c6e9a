"""How many candidates ForecastGrid answers itself, checked against grid2op's step: on danger states of
a grid's evaluation episodes (bench_step.py's), the DC screen's first 128 candidates of each, every
one simulated both ways.  Answers must equal grid2op's arrays exactly and a game over must be one;
prints the counts.  Run from the repository root:

    python docs/results/direct-lookahead/answered.py ieee36-neurips [--states 24]
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[3] / "scripts"))
from bench_step import danger_states

from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.datasets import resolve_grid
from magrid.grid.screening import GAME_OVER, ForecastGrid, ended, simulate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("env")
    parser.add_argument("--states", type=int, default=24)
    args = parser.parse_args()
    grid = resolve_grid(args.env)
    runner = EpisodeRunner(grid)
    greedy = runner.agent("greedy")
    counts: collections.Counter[str] = collections.Counter()
    for obs in danger_states(runner, grid, args.states):
        order = [(s, i) for s, i, _ in greedy.screen.rank(obs, greedy.candidates(obs))][:128]
        forecast = ForecastGrid(obs, greedy.action_space)
        counts["states where ForecastGrid is available"] += forecast.available
        for sub_id, index in order:
            action = greedy.action_sets.to_action(greedy.action_space, sub_id, index, obs)
            answer = forecast.direct(action)
            sim_obs, _, done, info = simulate(obs, action)
            if answer is None:
                counts["left to grid2op's step"] += 1
            elif answer == GAME_OVER:
                assert ended(done, info), "a game over grid2op does not end"
                counts["answered: game over"] += 1
            else:
                assert not done
                for name in ("rho", "load_v", "gen_v", "v_or", "v_ex", "topo_vect"):
                    np.testing.assert_array_equal(getattr(answer, name), getattr(sim_obs, name), err_msg=name)
                counts["answered: grid2op's arrays exactly"] += 1
                counts["  of which after a cascade"] += bool(
                    (np.asarray(info.get("disc_lines", [])) >= 0).any()
                )
    print(f"{args.env}, {args.states} danger states:")
    for name, value in counts.items():
        print(f"  {name:40s} {value}")


if __name__ == "__main__":
    main()
