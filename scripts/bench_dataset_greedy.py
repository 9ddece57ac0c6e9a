"""Greedy's decision time in danger on a dataset path: its resolved (built) action sets against all.

    python scripts/bench_dataset_greedy.py --env PATH [--states 3] [--sample 400] [--out FILE.json]

The states are the most loaded do-nothing states of the grid's training split (the builder's search);
the experts are woken in each of them whatever its loading (``danger_rho = 0``), since some shipped
grids never reach the danger threshold.  Timed per state: ``greedy`` (the screened expert) with the
resolved sets and with every configuration, and the exhaustive search (``greedy-exhaustive``) with the
resolved sets.  The exhaustive search over every configuration is too slow to run whole on a 118-bus
grid (tens of thousands of simulations per step), so ``--sample`` of its legal configurations are
simulated and the time per simulation times their number is reported (``..._extrapolated``).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from magrid.agents.references import make_reference_agent, simulated_max_rho
from magrid.errors import run_script
from magrid.grid.action_builder import find_stressed_states, replay
from magrid.grid.actions import KEEP, ActionSets, load_action_sets
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env
from magrid.io import atomic_write_text


def legal(sets: ActionSets, obs: object) -> list[tuple[int, int]]:
    return [(s, int(k)) for s in sets.sub_ids for k in np.flatnonzero(sets.legal_mask(obs, s)) if k != KEEP]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--states", type=int, default=3)
    parser.add_argument("--sample", type=int, default=400, help="simulations timed of the full enumeration")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None)
    args = parser.parse_args()
    grid = resolve_grid(args.env)
    env = make_env(grid)
    built = load_action_sets(env, grid.action_sets or grid.name)
    full = ActionSets.enumerate_all(env, grid.name)
    rng = np.random.default_rng(args.seed)
    rows = []
    for state in find_stressed_states(grid, env, args.states, seeds=1):
        obs = replay(env, state)
        timed = {}
        for label, name, sets in (
            ("built_greedy_s", "greedy", built),
            ("built_exhaustive_s", "greedy-exhaustive", built),
            ("full_greedy_s", "greedy", full),
        ):
            agent = make_reference_agent(name, env, sets, danger_rho=0.0)
            t0 = time.perf_counter()
            agent.act(obs, 0.0)
            timed[label] = round(time.perf_counter() - t0, 2)
        candidates = legal(full, obs)
        picks = rng.choice(len(candidates), size=min(args.sample, len(candidates)), replace=False)
        t0 = time.perf_counter()
        for i in picks:
            sub_id, index = candidates[i]
            simulated_max_rho(obs, full.to_action(env.action_space, sub_id, index, obs))
        per_sim = (time.perf_counter() - t0) / len(picks)
        rows.append(
            {
                "state": f"{state.spec.label} seed {state.seed} step {state.step}",
                "max_rho": round(state.max_rho, 3),
                "built_legal": len(legal(built, obs)),
                **timed,
                "full_legal": len(candidates),
                "full_sims_timed": len(picks),
                "full_ms_per_sim": round(1000 * per_sim, 2),
                "full_exhaustive_s_extrapolated": round(per_sim * len(candidates), 1),
            }
        )
        print(json.dumps(rows[-1]), flush=True)
    summary = {
        "env": args.env,
        "recognised": grid.recognised,
        "built_configurations": built.total_configs,
        "all_configurations": full.total_configs,
        **{
            f"{key}_mean": round(float(np.mean([r[key] for r in rows])), 2)
            for key in (
                "built_greedy_s",
                "built_exhaustive_s",
                "full_greedy_s",
                "full_exhaustive_s_extrapolated",
                "full_ms_per_sim",
            )
        },
        "states": rows,
    }
    print(json.dumps({k: v for k, v in summary.items() if k != "states"}))
    if args.out:
        atomic_write_text(args.out, json.dumps(summary, indent=2))


if __name__ == "__main__":
    run_script(main)
