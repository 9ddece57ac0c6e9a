"""Measure the cost of a step, in one run, as ratios to the grid2op do-nothing step.

    python scripts/bench_step.py --env ieee36 [--steps 300] [--out runs/bench]

Measured on the same machine in the same process, one after the other:
* raw power flow: ``backend.runpf()`` on a copy of the backend (lightsim2grid's Newton-Raphson);
* grid2op step: ``env.step(do_nothing)`` with grid2op's default reward;
* magrid step: ``env.step`` with the normalised paper reward, plus the safety indicators;
* the PettingZoo ``SubstationParallelEnv`` step (graph, masks and observations included, every agent
  proposing keep, no skipping of safe steps so that one call is one grid step);
* each reference agent's decision (``agent.act``): mean over the same episode prefix, and mean over
  up to 8 do-nothing states of that episode in danger (max loading >= the grid's ``danger_rho``), where
  the experts simulate.
Prints a table, and saves ``step_costs_<env>.json`` and a bar chart ``step_costs_<env>.png``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from magrid.agents.references import REFERENCE_AGENTS
from magrid.evaluation import EpisodeRunner
from magrid.grid.make import make_env, reset_episode, resolve_grid, sized
from magrid.grid.safety import SafetyModel


def time_env_steps(env, spec, steps: int, safety: SafetyModel | None) -> float:
    """Mean seconds per do-nothing step over ``steps`` steps (resets excluded)."""
    reset_episode(env, spec, seed=0)
    total, n = 0.0, 0
    do_nothing = env.action_space({})
    while n < steps:
        t0 = time.perf_counter()
        obs, _, done, _ = env.step(do_nothing)
        if safety is not None and not done:
            safety.indicators(obs)
        total += time.perf_counter() - t0
        n += 1
        if done:
            reset_episode(env, spec, seed=n)
    return total / n


def time_parallel_env_steps(grid, steps: int) -> float:
    from magrid.marl import SubstationParallelEnv

    env = SubstationParallelEnv(grid, split="eval", skip_safe_steps=False)
    env.reset(seed=0)
    total, n = 0.0, 0
    while n < steps:
        t0 = time.perf_counter()
        env.step({})
        total += time.perf_counter() - t0
        n += 1
        if not env.agents:
            env.reset()
    env.close()
    return total / n


def stressed_observations(runner: EpisodeRunner, spec, danger_rho: float, n: int) -> list:
    """Up to ``n`` do-nothing observations of the episode with max loading >= ``danger_rho``."""
    env = runner.env
    obs = reset_episode(env, spec, seed=0)
    found, done = [], False
    while not done and len(found) < n:
        if float(obs.rho.max()) >= danger_rho:
            found.append(obs.copy())
        obs, _, done, _ = env.step(env.action_space({}))
    return found


def time_powerflow(env, repeats: int) -> float:
    backend = env.backend.copy()
    backend.runpf()
    t0 = time.perf_counter()
    for _ in range(repeats):
        backend.runpf()
    return (time.perf_counter() - t0) / repeats


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="ieee36")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--out", default="runs/bench")
    args = parser.parse_args()

    grid = resolve_grid(args.env)
    spec = sized(grid.splits.eval[0], grid)
    plain = make_env(grid)
    runner = EpisodeRunner(grid)
    figures: dict[str, float] = {}
    figures["grid2op step (do-nothing)"] = time_env_steps(plain, spec, args.steps, None)
    figures["raw power flow"] = time_powerflow(plain, args.steps)
    figures["magrid step (paper reward + indicators)"] = time_env_steps(
        runner.env, spec, args.steps, runner.safety
    )
    figures["ParallelEnv step (graph, masks, obs)"] = time_parallel_env_steps(grid, args.steps)
    for name in REFERENCE_AGENTS:
        result = runner.play(name, spec.model_copy(update={"length": args.steps}), seed=0, keep_steps=False)
        figures[f"{name} decision (mean over steps)"] = result.metrics["decision_ms"] / 1000.0
    stressed = stressed_observations(runner, spec, grid.danger_rho, n=8)
    for name in REFERENCE_AGENTS:
        agent = runner.agent(name)
        t0 = time.perf_counter()
        for obs in stressed:
            agent.act(obs, 0.0, False)
        figures[f"{name} decision (in danger)"] = (time.perf_counter() - t0) / max(len(stressed), 1)
    base = figures["grid2op step (do-nothing)"]
    print(f"{args.env}: per-step cost, ratio to the grid2op do-nothing step ({1000 * base:.3f} ms)")
    rows = []
    for name, seconds in figures.items():
        rows.append({"what": name, "ms": 1000 * seconds, "ratio": seconds / base})
        print(f"  {name:45s} {1000 * seconds:9.3f} ms   x{seconds / base:8.3f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"step_costs_{args.env}.json").write_text(
        json.dumps({"env": args.env, "steps": args.steps, "rows": rows}, indent=2)
    )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.8))
    names = [r["what"] for r in rows]
    ratios = np.array([r["ratio"] for r in rows])
    ax.barh(names, ratios, color=["#888" if "step" in n or "flow" in n else "#3a7" for n in names])
    ax.set_xscale("log")
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_xlabel("time per step / grid2op do-nothing step (log scale)")
    ax.set_title(f"{args.env}: cost per step ({1000 * base:.2f} ms = 1)")
    ax.invert_yaxis()
    fig.tight_layout()
    fig.savefig(out / f"step_costs_{args.env}.png", dpi=120)
    print(f"saved {out / f'step_costs_{args.env}.png'}")


if __name__ == "__main__":
    main()
