"""The official L2RPN score of the competition a grid comes from, computed by grid2op itself.

``magrid evaluate --score l2rpn`` runs :mod:`grid2op.utils`' score class of the dataset (L2RPN 2020
for the 14- and 36-bus grids, WCCI 2022 for the 118-bus grid, ICAPS 2021 and IDF 2023 for theirs):
it first plays do-nothing and the line-reconnection baseline on the same scenarios, then the agent,
and scores each scenario against them (do-nothing scores 0 on the 2020 scale, 100 is perfect; see
grid2op's docs for each competition's formula).  The scenarios are the dataset's time series from
their start, ``nb_scenario`` of them, cut at the grid's episode length, with magrid's seeds: grid2op's
protocol, not magrid's held-out windows, so the score sits beside the paper's metrics rather than on
the same episodes; every result says which episodes it scored (``episodes``, ``scenarios``) and the
command line prints it under the table.

grid2op stores the baselines' statistics (a few MB) inside the folder of the environment it scores.
For the datasets shipped in the grid2op package that folder is inside an installed package, so the
score runs on a mirror of the dataset under magrid's cache (``$MAGRID_CACHE/l2rpn/<grid2op
version>/<dataset>-<hash>``, default ``~/.cache/magrid``): symbolic links to the dataset's files, and
the statistics, computed once, beside them.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from magrid.agents.references import make_reference_agent
from magrid.config import PolicyOptions
from magrid.errors import MagridInputError
from magrid.grid.actions import load_action_sets
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import chronic_names, episode_length, make_env
from magrid.llm.backends import cache_dir
from magrid.runs.policy import load_policy_agent
from magrid.runs.rundir import RunDir


def statistics_home(dataset_dir: Path) -> Path:
    """The cached mirror of ``dataset_dir`` in which grid2op may write its score statistics.

    Links, not copies: a full competition dataset is gigabytes.  Built in a temporary folder and
    renamed into place, so two evaluations starting at once never see a half-made mirror.
    """
    import grid2op

    source = dataset_dir.resolve()
    key = hashlib.sha1(str(source).encode()).hexdigest()[:10]
    home = cache_dir() / "l2rpn" / grid2op.__version__ / f"{source.name}-{key}"
    if home.is_dir():
        return home
    home.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{source.name}-", dir=home.parent))
    for entry in source.iterdir():
        if entry.name == "__pycache__" or entry.name.startswith("_statistics"):
            continue  # grid2op's own outputs stay out of the mirror
        (tmp / entry.name).symlink_to(entry)
    try:
        os.rename(tmp, home)
    except OSError:  # another process made it first
        shutil.rmtree(tmp, ignore_errors=True)
    return home


def score_class(dataset: str) -> Any:
    from grid2op.utils import ScoreICAPS2021, ScoreL2RPN2020, ScoreL2RPN2022

    name = dataset.lower()
    if "wcci_2022" in name:
        return ScoreL2RPN2022
    if "icaps_2021" in name:
        return ScoreICAPS2021
    if "idf_2023" in name:
        from grid2op.utils import ScoreL2RPN2023

        return ScoreL2RPN2023
    if "l2rpn" in name:
        return ScoreL2RPN2020
    raise MagridInputError(f"--score l2rpn: {dataset} is not an L2RPN competition dataset")


def l2rpn_scores(
    grid_name: str,
    agents: list[str],
    episodes: int,
    seed: int = 0,
    options: PolicyOptions | None = None,
    action_sets: str | None = None,
) -> dict[str, dict[str, Any]]:
    """Per agent: mean score, per-scenario scores, steps survived and scenario lengths.

    Trained runs act as ``options`` say (``magrid evaluate``'s checkpoint, shield and acting options,
    default as each run was configured) and the references draw from ``action_sets`` where given, so
    the score is of the agents the same command evaluated."""
    import numpy as np

    grid = resolve_grid(grid_name)
    scorer_cls = score_class(grid.dataset)
    shipped = make_env(grid)
    home = statistics_home(Path(shipped.get_path_env()))
    shipped.close()
    env = make_env(grid.model_copy(update={"dataset": str(home), "test": False}))
    names = chronic_names(env)
    n = min(episodes, len(names))
    length = episode_length(env) if grid.episode_length is None else grid.episode_length
    scorer = scorer_cls(
        env,
        env_seeds=[seed + i for i in range(n)],
        agent_seeds=[seed + i for i in range(n)],
        nb_scenario=n,
        max_step=int(length),
        verbose=0,
    )
    sets = load_action_sets(env, grid.action_sets or grid.name, action_sets)
    described = (
        f"grid2op's protocol, not the evaluation episodes: time series {', '.join(names[:n])} from their "
        f"first step, {int(length)} steps each, seeds {seed}..{seed + n - 1}"
    )
    out: dict[str, dict[str, Any]] = {}
    for name in agents:
        agent = (
            load_policy_agent(name, env, options)
            if RunDir(name).is_run()
            else make_reference_agent(name, env, sets, grid.danger_rho)
        )
        scores, survived, total = scorer.get(agent)
        out[name] = {
            "score": float(np.mean(scores)),
            "per_scenario": [float(s) for s in scores],
            "survived": [int(s) for s in survived],
            "total": [int(t) for t in total],
            "scorer": scorer_cls.__name__,
            "episodes": described,
            "scenarios": names[:n],
            "statistics": str(home),
        }
    env.close()
    return out
