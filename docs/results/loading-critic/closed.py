"""Play ``fit.py``'s loading critics as a pure policy (no simulation at decision) in closed loop.

Out of danger (max loading below ``--act-rho``) the agent does what a trained run does there
(``safe_mode_action``: reconnect lines, revert to the reference topology); in danger it runs the legal
joint action the critic ranks first when its predicted drop of the max loading exceeds the margin,
else keeps.  Each model and margin is played on the same episodes, beside doing nothing and the
greedy expert (``--references``).

    python docs/results/loading-critic/closed.py --model m0.pt --model m1.pt --margins 0.02,0.05 \\
        --split train --episodes 24 --seed 2000 --out choice.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from grid2op.Agent import BaseAgent

sys.path.insert(0, str(Path(__file__).parent))
from fit import LoadingCritic

from magrid.agents.references import safe_mode_action
from magrid.config import train_config
from magrid.evaluation.runner import EpisodeRunner
from magrid.grid.datasets import resolve_grid
from magrid.grid.graph import GraphBuilder
from magrid.grid.make import episode_plan


class LoadingCriticAgent(BaseAgent):
    def __init__(self, runner: EpisodeRunner, path: str, margin: float, act_rho: float) -> None:
        super().__init__(runner.env.action_space)
        blob = torch.load(path, weights_only=True)
        self.critic = LoadingCritic(blob["grid"])
        self.critic.load_state_dict(blob["state"])
        self.critic.eval()
        self.sets, self.layout = runner.action_sets, self.critic.layout
        frame_stack = train_config(grid=blob["grid"]).model.frame_stack
        self.graphs = GraphBuilder(runner.env, runner.safety, frame_stack)
        self.margin, self.act_rho, self.last_step, self.changes = margin, act_rho, -1, 0

    def act(self, observation, reward, done=False):
        obs, step = observation, int(observation.current_step)
        fresh = step <= self.last_step or self.last_step < 0
        graph = self.graphs.reset(obs) if fresh else self.graphs.push(obs)
        self.last_step = step
        if float(obs.rho.max()) < self.act_rho:
            return safe_mode_action(obs, self.action_space, self.sets, self.act_rho, reconnect=True)
        masks = self.sets.legal_masks(obs, sub_ids=self.layout.sub_ids)
        slots = np.concatenate([masks[s] for s in self.layout.sub_ids])
        legal = np.concatenate([[True], slots[self.layout.joint_slot]])
        with torch.no_grad():
            x = torch.from_numpy(np.asarray(graph.x, np.float32)[None])
            edge_attr = torch.from_numpy(np.asarray(graph.edge_attr, np.float32)[None])
            predicted = self.critic(x, edge_attr)[0].numpy()
        predicted = np.where(legal, predicted, np.inf)
        best = int(predicted.argmin())
        if best == 0 or predicted[best] >= -self.margin:
            return self.action_space({})
        self.changes += 1
        sub_id, index = self.layout.joint_actions[best - 1]
        return self.sets.to_action(self.action_space, sub_id, index, obs)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="ieee36-neurips")
    parser.add_argument("--model", action="append", required=True)
    parser.add_argument("--margins", default="0.02,0.05")
    parser.add_argument("--act-rho", type=float, default=0.95)
    parser.add_argument("--split", default="eval")
    parser.add_argument("--episodes", type=int, default=9)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--references", default="do-nothing,greedy")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    grid = resolve_grid(args.env)
    runner = EpisodeRunner(grid)
    plan = episode_plan(grid, runner.env, args.episodes, seed=args.seed, split=args.split)
    players = [(name, name) for name in args.references.split(",") if name]
    for margin in (float(m) for m in args.margins.split(",")):
        for path in args.model:
            name = f"{Path(path).stem} margin {margin}"
            runner._agents[name] = LoadingCriticAgent(runner, path, margin, args.act_rho)
            players.append((name, name))
    results = {}
    for name, key in players:
        t0 = time.perf_counter()
        played = [runner.play(key, spec, seed=seed, keep_steps=False).metrics for spec, seed in plan]
        survival = [int(m["survival_steps"]) for m in played]
        agent = runner.agent(key)
        results[name] = {
            "survival": survival,
            "episode_length": [int(m["episode_length"]) for m in played],
            "mean": float(np.mean(survival)),
            "safety_cost": float(np.mean([m["safety_cost"] for m in played])),
            "changes": getattr(agent, "changes", None),
        }
        print(
            f"{name:32s} {np.mean(survival):7.1f}  SafetyCost {results[name]['safety_cost']:.3f}  "
            f"{survival}  ({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
    Path(args.out).write_text(json.dumps({"args": vars(args), "results": results}, indent=2))


if __name__ == "__main__":
    main()
