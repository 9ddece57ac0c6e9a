"""Teacher episodes with every legal configuration's simulated outcome (docs/results/loading-critic/).

Plays ``magrid teach``'s episodes (the same sequence: ``--seed``, episode ``i``; the fast greedy expert
deciding every danger step, ``magrid.runs.teacher.play_episode``) and, at each decision, simulates
keep and every legal configuration of every substation on keep's forecast network
(``ForecastGrid``, grid2op's numbers): ``all_rho`` (decisions, joint actions), the simulated max
loading of each joint action in the critics' order (keep first; NaN where the masks refuse it, inf
where it ends the game).  The expert itself is unchanged (its decision is made as ``teach`` makes
it, after the extra simulations), so the episodes are ``teach``'s.

    python docs/results/loading-critic/collect.py --env ieee36-neurips --episodes 40 --out DIR [--workers 2]
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from magrid.agents import references
from magrid.config import train_config
from magrid.grid.datasets import with_dataset, with_safe_mode
from magrid.marl.parallel_env import SubstationParallelEnv
from magrid.nn.heads import ActionLayout
from magrid.runs import teacher

RECORDED: list[np.ndarray] = []  # one row per decision of the episode being played
_expert_choice = references._TopologyExpert.topology_choice


def _recording_choice(self, obs):
    """The expert's decision, after every legal candidate's simulation is recorded (what ``magrid
    teach --all-candidates`` now records itself, by the same function)."""
    RECORDED.append(teacher.candidate_loadings(self, ActionLayout.from_action_sets(self.action_sets), obs))
    return _expert_choice(self, obs)


def play(job: tuple[str, float, int, int, str]) -> int:
    grid, danger_rho, seed, index, out = job
    references._TopologyExpert.topology_choice = _recording_choice
    config = with_safe_mode(with_dataset(train_config(grid=grid, danger_rho=danger_rho)))
    config = config.model_copy(update={"noop_configs": "mask"})  # as teach records
    RECORDED.clear()
    data = teacher.play_episode(config, index, seed, SubstationParallelEnv.from_config(config))
    data["all_rho"] = np.stack(RECORDED)
    assert len(data["all_rho"]) == len(data["joint"])
    np.savez_compressed(Path(out) / f"episode-{index:05d}.npz", **data)
    return index


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="ieee36-neurips")
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=1000, help="magrid teach's --seed (its default)")
    parser.add_argument("--danger-rho", type=float, default=0.85)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    todo = [i for i in range(args.episodes) if not (out / f"episode-{i:05d}.npz").exists()]
    jobs = [(args.env, args.danger_rho, args.seed, i, str(out)) for i in todo]
    t0 = time.perf_counter()
    with mp.get_context("spawn").Pool(args.workers) as pool:
        for done, index in enumerate(pool.imap_unordered(play, jobs), 1):
            print(f"episode {index} ({done}/{len(jobs)}, {time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
