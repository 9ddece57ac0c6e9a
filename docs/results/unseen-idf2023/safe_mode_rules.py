"""The first-use safe-mode decision on l2rpn_idf_2023, three ways: doing nothing, the classic reconnect
agent (the decision's proxy until 2026-12-25), and safe mode's checked reconnection out of danger (no
revert; nothing else in danger; the decision's player since), on exactly the episodes and seeds
decide_reconnect plays.  Builds nothing (``build=False``): the network's first use is not needed."""

import math
import pathlib
import sys
import time

import grid2op
import numpy as np

from magrid.config import dataset_build_defaults
from magrid.grid.datasets import _chronics, resolve_dataset, sampled_train
from magrid.grid.make import make_env, reset_episode, training_episodes
from magrid.grid.screening import best_reconnection, reconnection_is_safe


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "l2rpn_idf_2023"
    path = pathlib.Path(grid2op.__file__).parent / "data" / name
    grid = resolve_dataset(path, "--env", build=False)
    env = make_env(grid)
    settings = dataset_build_defaults()
    sample = sampled_train(grid, _chronics(env), settings.chronics)
    splits = sample.splits
    seeds = max(settings.seeds, math.ceil(settings.reconnect_episodes / len(splits.train)))
    print("danger", grid.danger_rho, "train", [s.label for s in splits.train], "seeds", seeds, flush=True)
    survival = {"do-nothing": [], "reconnect": [], "checked": []}
    t0 = time.time()
    for spec, seed in training_episodes(sample, splits, seeds):
        row = {}
        for agent, steps in survival.items():
            obs = reset_episode(env, spec, seed)
            survived, done, reconnections = 0, False, 0
            while not done:
                action = env.action_space({})
                if agent != "do-nothing":
                    found = best_reconnection(obs, env.action_space)
                    danger = grid.danger_rho
                    calm = obs.rho.max() < danger
                    checked = found and calm and reconnection_is_safe(obs, env.action_space, found[1], danger)
                    if found and (agent == "reconnect" or checked):
                        action, reconnections = found[0], reconnections + 1
                obs, _, done, _ = env.step(action)
                survived += 1
            steps.append(survived)
            row[agent] = (survived, reconnections)
        print(spec.label, seed, row, f"{time.time() - t0:.0f} s", flush=True)
    print({agent: round(float(np.mean(s)), 1) for agent, s in survival.items()})


if __name__ == "__main__":
    main()
