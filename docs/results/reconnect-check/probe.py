"""Why did ieee118's 1e-3 seed 2 end its held-out episodes at step 61?  Plays one held-out episode
(episode i with seed i, as `magrid evaluate --seed 0` does) with a run and prints, at each line
reconnection it makes, keep's and the reconnection's simulated max loading.

    python docs/results/reconnect-check/probe.py RUN_FOLDER GRID [EPISODE]

On the code before the check, with experiments/loading-lr-ieee118/compare/runs/safety-sac+teacher+loading/
seed-2 and ieee118, episode 0: "step 59: max rho now 0.864; reconnect [138]: simulated 1.959, keep
simulated 0.857", then the game ends at step 61; with the check that reconnection is refused and the
episode lasts 67 steps.
"""

from __future__ import annotations

import sys
from typing import Any

from magrid.config import PolicyOptions
from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import episode_plan
from magrid.grid.screening import simulated_max_rho


def main() -> None:
    run, grid_name = sys.argv[1], sys.argv[2]
    episode = int(sys.argv[3]) if len(sys.argv) > 3 else 0
    grid = resolve_grid(grid_name)
    runner = EpisodeRunner(grid, policy=PolicyOptions())
    agent = runner.agent(run)
    spec, seed = episode_plan(grid, runner.env, episode + 1, 0, "eval")[episode]
    decide = agent.act

    def act(obs: Any, reward: float, done: bool = False) -> Any:
        action = decide(obs, reward, done)
        lines = action.as_dict().get("set_line_status", {}).get("connected_id", [])
        if len(lines):
            keep = simulated_max_rho(obs, runner.env.action_space({}))
            mine, ids = simulated_max_rho(obs, action), [int(i) for i in lines]
            print(
                f"step {obs.current_step}: max rho now {obs.rho.max():.3f}; reconnect {ids}: "
                f"simulated {mine:.3f}, keep simulated {keep:.3f}"
            )
        return action

    agent.act = act
    result = runner.play(run, spec, seed)
    print("survived", result.metrics["survival_steps"], "steps")


if __name__ == "__main__":
    main()
