"""Measure the cost of a step and of the experts' decisions, in one run, as ratios to the grid2op step.

    python scripts/bench_step.py --env ieee36 [--steps 300] [--states 24] [--slow-states 4] [--repeats 3]
        [--out runs/bench] [--run RUN --shield 16 --shield-act-rho 0.85 --shield-screen 8
         --shield-unsafe 128 --gate actor --checkpoint best]

Measured on the same machine in the same process:

* raw power flow: ``backend.runpf()`` on a copy of the backend (lightsim2grid's Newton-Raphson);
* grid2op step: ``env.step(do_nothing)`` with grid2op's default reward;
* magrid step: ``env.step`` with the normalised paper reward, plus the safety indicators;
* the PettingZoo ``SubstationParallelEnv`` step (graph, masks and observations included, every agent
  proposing keep, no skipping of safe steps so that one call is one grid step);
* one look-ahead: ``obs.simulate`` against :func:`magrid.grid.screening.simulate` (the same forecast
  step without the copy of the simulated observation) and against one power flow of
  :class:`magrid.grid.screening.ForecastGrid` (the same numbers; its share of candidates answered,
  the rest left to grid2op's step), and the DC screen of every candidate (after its first call, which
  factorises the network once);
* each reference agent's decision (``agent.act``): mean over the same episode prefix, and mean over
  ``--states`` do-nothing states of the *evaluation* episodes in danger (max loading >= the grid's
  ``danger_rho``), where the experts simulate; ``greedy-exhaustive (obs.simulate)`` is the search as it
  was before the fast look-ahead, timed on ``--slow-states`` of those states;
* the fast greedy again with every candidate through grid2op's step (``direct`` off): what
  ForecastGrid saves it;
* with ``--run`` (repeatable), each trained run's decision on the same danger states, acting as the
  ``--shield*`` / ``--checkpoint`` options say (:class:`magrid.config.PolicyOptions`): the
  shielded agent's cost beside the experts' in one process, so the ratio does not depend on the load;
  then again with its shield's candidates through grid2op's step; a shielded run also without its
  shield (K = 0: the graph, the encoder, the heads and the coordinator, no simulation), the part of
  its decision the greedy expert does not pay;
* how the danger decisions are timed (all but the exhaustive searches): every agent first decides
  each state once untimed (a freshly loaded agent's first decisions pay one-off costs -- torch's first
  forward pass, its DC screen's first factorisation -- that an evaluation of hundreds of decisions
  does not), then ``--repeats`` rounds, state by state with the agents in turn, the order rotated
  from state to state so that each follows each other as often (agents share grid2op's forecast
  environment and the CPU's caches) and a slow spell of a shared machine falls on all alike; each
  figure is the mean over the rounds, and each run's ratio to the fast greedy is also given per
  round (its spread).  ``--repeats 0`` times one cold pass per agent, one agent after the other: the
  protocol of the benches before 2026-12-24;
* the screen's ranking quality on the danger states: the share where the exhaustive search's best
  configuration is in the screened top N (N = 8, 32, 128), and how often ``greedy`` and
  ``greedy-exhaustive`` take the same action.

Prints tables, and saves ``step_costs_<env>.json`` and the charts ``step_costs_<env>.png`` (cost
ratios) and ``screen_recall_<env>.png`` (ranking quality).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from magrid.agents.references import REFERENCE_AGENTS, ExhaustiveGreedyAgent, make_reference_agent
from magrid.cli.flags import acting_options, add_acting_flags
from magrid.config import PolicyOptions, validated
from magrid.errors import run_script
from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import episode_plan, make_env, reset_episode, sized
from magrid.grid.safety import SafetyModel
from magrid.grid.screening import DCScreen, ForecastGrid, ended, simulate
from magrid.runs.policy import load_policy_agent

TOP_N = (8, 32, 128)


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


def danger_states(runner: EpisodeRunner, grid, n: int, gap: int = 6) -> list:
    """Up to ``n`` do-nothing states of the evaluation episodes in danger, ``gap`` steps apart at least."""
    env = runner.env
    found: list = []
    for spec, seed in episode_plan(grid, env, max(n, 1), seed=0, split="eval"):
        obs = reset_episode(env, spec, seed=seed)
        done, step, last = False, 0, -gap
        while not done and len(found) < n:
            if float(obs.rho.max()) >= grid.danger_rho and step - last >= gap:
                found.append(obs.copy())
                last = step
            obs, _, done, _ = env.step(env.action_space({}))
            step += 1
        if len(found) >= n:
            break
    return found


def time_powerflow(env, repeats: int) -> float:
    backend = env.backend.copy()
    backend.runpf()
    t0 = time.perf_counter()
    for _ in range(repeats):
        backend.runpf()
    return (time.perf_counter() - t0) / repeats


def time_lookahead(env, sets, obs, screen: DCScreen) -> dict[str, float]:
    """Seconds per ``obs.simulate`` and per fast simulation (same candidates), and per DC screen."""
    expert = ExhaustiveGreedyAgent(env.action_space, sets)
    actions = [sets.to_action(env.action_space, s, i, obs) for s, i in expert.candidates(obs)[:200]]
    t0 = time.perf_counter()
    for action in actions:
        obs.simulate(action)
    slow = (time.perf_counter() - t0) / len(actions)
    t0 = time.perf_counter()
    for action in actions:
        simulate(obs, action)
    fast = (time.perf_counter() - t0) / len(actions)
    t0 = time.perf_counter()
    forecast = ForecastGrid(obs, expert.action_space)  # its keep simulation counted in, once
    answered = sum(forecast.direct(action) is not None for action in actions)
    direct = (time.perf_counter() - t0) / len(actions)
    candidates = expert.candidates(obs)
    screen.rank(obs, candidates)  # the first call factorises the network: not a decision's cost
    t0 = time.perf_counter()
    for _ in range(10):
        screen.rank(obs, candidates)
    return {
        "simulate": slow,
        "fast": fast,
        "direct": direct,
        "direct_share": answered / len(actions),
        "screen": (time.perf_counter() - t0) / 10,
        "candidates": len(candidates),
    }


def time_decisions(agent, states: list) -> float:
    """Seconds per decision of one pass over ``states``, as the agent is (cold if just made)."""
    t0 = time.perf_counter()
    for obs in states:
        agent.act(obs, 0.0, False)
    return (time.perf_counter() - t0) / max(len(states), 1)


def time_decisions_together(agents: dict[str, object], states: list, repeats: int) -> dict[str, list[float]]:
    """Seconds per decision of each agent in each of ``repeats`` rounds, after one untimed pass: each
    round goes state by state, every agent deciding it in turn (see the module docstring)."""
    for agent in agents.values():
        time_decisions(agent, states)  # untimed: the one-off costs
    rounds: dict[str, list[float]] = {name: [] for name in agents}
    names = list(agents)
    for _ in range(repeats):
        spent = dict.fromkeys(agents, 0.0)
        for i, obs in enumerate(states):
            for name in names[i % len(names) :] + names[: i % len(names)]:  # each agent after each other
                t0 = time.perf_counter()
                agents[name].act(obs, 0.0, False)
                spent[name] += time.perf_counter() - t0
        for name in agents:
            rounds[name].append(spent[name] / max(len(states), 1))
    return rounds


class _SlowExhaustive(ExhaustiveGreedyAgent):
    """The exhaustive search as it was: every candidate through ``obs.simulate`` (copy included)."""

    def simulated(self, obs, candidates, forecast=None):  # no forecast: every candidate simulated
        found = []
        for sub_id, index in candidates:
            sim_obs, _, done, info = obs.simulate(
                self.action_sets.to_action(self.action_space, sub_id, index, obs)
            )
            found.append((sub_id, index, float("inf") if ended(done, info) else float(sim_obs.rho.max())))
        return found


def ranking_quality(runner: EpisodeRunner, states: list) -> dict[str, float]:
    """Exhaustive best in the screened top N, and same action of greedy and greedy-exhaustive."""
    env, sets = runner.env, runner.action_sets
    screen = DCScreen(env, sets)
    exhaustive = ExhaustiveGreedyAgent(env.action_space, sets)
    hits = {n: 0 for n in TOP_N}
    ranked_states = 0
    same_action = 0
    fast, full = runner.agent("greedy"), runner.agent("greedy-exhaustive")
    for obs in states:
        order = [(s, i) for s, i, _ in screen.rank(obs, exhaustive.candidates(obs))]
        simulated = {(s, i): rho for s, i, rho in exhaustive.simulated(obs, order)}
        finite = {k: v for k, v in simulated.items() if np.isfinite(v)}
        if finite:
            ranked_states += 1
            best = min(finite, key=finite.get)
            for n in TOP_N:
                hits[n] += best in order[:n]
        same_action += fast.act(obs, 0.0, False) == full.act(obs, 0.0, False)
    quality = {f"best in top {n}": hits[n] / max(ranked_states, 1) for n in TOP_N}
    quality["states ranked"] = ranked_states
    quality["same action as greedy-exhaustive"] = same_action / max(len(states), 1)
    return quality


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="ieee36")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--states", type=int, default=24, help="danger states of the evaluation episodes")
    parser.add_argument("--slow-states", type=int, default=4, help="danger states timed with obs.simulate")
    parser.add_argument("--out", default="runs/bench")
    parser.add_argument("--run", action="append", default=[], help="a trained run to time as well")
    parser.add_argument("--shield", type=int, default=None, help="--run: the shield's K (default: the run's)")
    add_acting_flags(parser)  # --run: how the runs act (--gate, --shield-act-rho, ...)
    parser.add_argument("--checkpoint", choices=["last", "best"], default="last")
    parser.add_argument(
        "--repeats", type=int, default=3, help="timed rounds of the danger decisions (0: one cold pass each)"
    )
    args = parser.parse_args()
    acting = {**acting_options(args), "checkpoint": args.checkpoint, "shield": args.shield}
    options = validated(PolicyOptions, acting, "bench_step.py")  # out of range: one line, before any timing

    grid = resolve_grid(args.env)
    spec = sized(grid.splits.eval[0], grid) if grid.splits else None
    plain = make_env(grid)
    runner = EpisodeRunner(grid)
    spec = spec or episode_plan(grid, runner.env, 1, seed=0)[0][0]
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
    states = danger_states(runner, grid, args.states)
    if states:
        look = time_lookahead(
            runner.env, runner.action_sets, states[0], DCScreen(runner.env, runner.action_sets)
        )
        figures["one obs.simulate"] = look["simulate"]
        figures["one fast simulate (no copy)"] = look["fast"]
        figures[f"one direct power flow (ForecastGrid; {look['direct_share']:.0%} answered)"] = look["direct"]
        figures[f"DC screen of {look['candidates']} candidates"] = look["screen"]
    timed: dict[str, object] = {}  # the danger decisions' agents, each its own instance
    for name in REFERENCE_AGENTS:
        timed[f"{name} decision (in danger)"] = runner.agent(name)
    stepped = make_reference_agent("greedy", runner.env, runner.action_sets, grid.danger_rho)
    stepped.direct = False  # every candidate through grid2op's step, as before ForecastGrid
    timed["greedy, grid2op's step per candidate, decision (in danger)"] = stepped
    runs: list[str] = []
    for run in args.run:
        agent = load_policy_agent(run, runner.env, options)
        run_label = f"{Path(run).parent.name}/{Path(run).name}"
        name = f"{run_label} (K={agent.shield.k})"
        runs.append(f"{name} decision (in danger)")
        timed[runs[-1]] = agent
        agent = load_policy_agent(run, runner.env, options)
        agent.shield.direct = False
        timed[f"{name}, grid2op's step per candidate, decision (in danger)"] = agent
        if agent.shield.k > 0:  # what the shield adds to the greedy's search: the network's own decision
            pure = load_policy_agent(run, runner.env, options.model_copy(update={"shield": 0}))
            runs.append(f"{run_label} (K=0, the network alone) decision (in danger)")
            timed[runs[-1]] = pure
    rounds: dict[str, list[float]] = {}
    if args.repeats > 0:  # the exhaustive searches once each: one-off costs are nothing beside a second
        slow_ones = {k: a for k, a in timed.items() if "exhaustive" in k}
        rounds = time_decisions_together(
            {k: a for k, a in timed.items() if k not in slow_ones}, states, args.repeats
        )
        rounds.update({k: [time_decisions(a, states)] for k, a in slow_ones.items()})
    else:
        rounds = {k: [time_decisions(a, states)] for k, a in timed.items()}
    for name in timed:
        figures[name] = float(np.mean(rounds[name]))
    greedy_rounds = np.asarray(rounds["greedy decision (in danger)"])
    spread = {  # each run's ratio to the fast greedy, per round
        name: (np.asarray(rounds[name]) / greedy_rounds).tolist()
        for name in runs
        if len(rounds[name]) > 1 and states  # no danger state: nothing was timed
    }
    slow = _SlowExhaustive(runner.env.action_space, runner.action_sets, grid.danger_rho)
    figures["greedy-exhaustive (obs.simulate) decision (in danger)"] = time_decisions(
        slow, states[: args.slow_states]
    )
    quality = ranking_quality(runner, states) if states else {}

    base = figures["grid2op step (do-nothing)"]
    exhaustive = figures.get("greedy-exhaustive decision (in danger)", float("nan"))
    print(
        f"{args.env}: per-step cost; {len(states)} danger states of the evaluation episodes "
        f"(max rho >= {grid.danger_rho}); {os.cpu_count()} CPUs"
    )
    print(f"  {'what':55s} {'ms':>10s} {'x grid2op step':>15s} {'x greedy-exhaustive':>20s}")
    rows = []
    for name, seconds in figures.items():
        rows.append(
            {
                "what": name,
                "ms": 1000 * seconds,
                "ratio": seconds / base,
                "ratio_exhaustive": seconds / exhaustive,
            }
        )
        print(f"  {name:55s} {1000 * seconds:10.3f} {seconds / base:15.2f} {seconds / exhaustive:20.4f}")
    if spread:
        print(f"each run against the fast greedy, per round ({args.repeats} rounds after one untimed pass):")
        for name, ratios in spread.items():
            print(f"  {name:55s} " + " ".join(f"{r:.3f}x" for r in ratios))
    if quality:
        print("screen ranking quality (danger states with a finite simulated best):")
        for name, value in quality.items():
            print(f"  {name:55s} {value:10.3f}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"step_costs_{args.env}.json").write_text(
        json.dumps(
            {
                "env": args.env,
                "steps": args.steps,
                "danger_states": len(states),
                "danger_rho": grid.danger_rho,
                "repeats": args.repeats,
                "rows": rows,
                "ratio_to_greedy_per_round": spread,
                "ranking": quality,
            },
            indent=2,
        )
    )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(12, 0.3 * len(rows) + 1.6))
    names = [r["what"] for r in rows]
    ratios = np.array([r["ratio"] for r in rows])
    colours = [  # grey: steps and look-aheads; red: the exhaustive search; orange: without ForecastGrid
        "#888"
        if "decision" not in n
        else "#c55"
        if "exhaustive" in n
        else "#e90"
        if "per candidate" in n
        else "#3a7"
        for n in names
    ]
    ax.barh(names, ratios, color=colours)
    ax.set_xscale("log")
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_xlabel("time / grid2op do-nothing step (log scale)")
    ax.set_title(f"{args.env}: cost per step or decision ({1000 * base:.2f} ms = 1)")
    ax.invert_yaxis()
    fig.tight_layout()
    fig.savefig(out / f"step_costs_{args.env}.png", dpi=120, bbox_inches="tight")  # long labels: all in
    if quality:
        fig, ax = plt.subplots(figsize=(4.5, 3.2))
        ax.bar([str(n) for n in TOP_N], [quality[f"best in top {n}"] for n in TOP_N], color="#3a7")
        ax.set_ylim(0, 1.05)
        ax.set_xlabel("screened candidates simulated (N)")
        ax.set_ylabel("exhaustive best in top N")
        ax.set_title(f"{args.env}: DC screen, {quality['states ranked']} danger states")
        fig.tight_layout()
        fig.savefig(out / f"screen_recall_{args.env}.png", dpi=120)
    print(f"saved {out / f'step_costs_{args.env}.png'} and {out / f'screen_recall_{args.env}.png'}")


if __name__ == "__main__":
    run_script(main)
