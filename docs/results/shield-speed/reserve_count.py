"""Where the shield's reserve runs, and what it finds, on the danger states of ``scripts/bench_step.py``.

Per state: keep's simulated max loading, the simulations, the best of the K = 16, how many reserve
candidates were simulated, the first of them under 1.0 (None: none) and the best found.

    python docs/results/shield-speed/reserve_count.py ENV RUN SHIELD_ACT_RHO     # from the repository root
"""

import sys

sys.path.insert(0, "scripts")
from bench_step import danger_states

from magrid.config import PolicyOptions
from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.datasets import resolve_grid
from magrid.runs.policy import load_policy_agent

env_name, run, act_rho = sys.argv[1], sys.argv[2], float(sys.argv[3])
grid = resolve_grid(env_name)
runner = EpisodeRunner(grid)
states = danger_states(runner, grid, 24)
options = PolicyOptions(shield=16, shield_act_rho=act_rho, shield_screen=8, shield_unsafe=128)
agent = load_policy_agent(run, runner.env, options)
simulate = agent.shield.outcome
loadings: list[float] = []  # every simulation's max loading in this decision (inf: game over)


def recorded(obs, action):
    outcome = simulate(obs, action)
    loadings.append(float("inf") if outcome.game_over else outcome.max_rho)
    return outcome


agent.shield.outcome = recorded
for obs in states:
    loadings.clear()
    agent.act(obs, 0.0, False)
    keep, first_k, reserve = loadings[0], loadings[1:17], loadings[17:]
    found = next((i for i, rho in enumerate(reserve) if rho < 1.0), None)
    best_k = min(first_k, default=float("inf"))
    best = min(loadings[1:], default=float("inf"))
    print(
        f"keep {keep:.3f}  simulations {len(loadings)}  best of K {best_k:.3f}  reserve {len(reserve)}"
        f"  first under 1.0 at {found}  best {best:.3f}"
    )
