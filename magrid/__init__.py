"""magrid: safe, LLM-guided, multi-agent reinforcement learning of power-grid topology control.

The Python API mirrors the command line (``magrid.train``, ``magrid.evaluate``, ...); names are
imported lazily so that ``import magrid`` stays fast.  The package is a ladder of layers, each folder
importing only the ones below it: ``config``/``errors``/``io`` (foundation), ``grid``, ``agents``,
``nn``, ``algos``, ``marl``, ``llm``, ``runs``, ``evaluation``, ``inspect``, ``experiments``, ``cli``.
See the README for a tour.
"""

from __future__ import annotations

import warnings
from typing import Any

from magrid.version import __version__

# grid2op warns at import about optional accelerators (numba) that lightsim2grid does not need, and
# its imports replace the warning filters, so a filter set here beforehand is lost: import it once,
# quietly, before anything else does.
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import grid2op
    import grid2op.Backend  # noqa: F401

_API = {
    "evaluate": ("magrid.evaluation.runner", "evaluate"),
    "EvalConfig": ("magrid.config", "EvalConfig"),
    "GridConfig": ("magrid.config", "GridConfig"),
    "resolve_grid": ("magrid.grid.datasets", "resolve_grid"),
    "make_env": ("magrid.grid.make", "make_env"),
    "load_action_sets": ("magrid.grid.actions", "load_action_sets"),
    "ActionSets": ("magrid.grid.actions", "ActionSets"),
    "SafetyModel": ("magrid.grid.safety", "SafetyModel"),
    "PaperReward": ("magrid.grid.reward", "PaperReward"),
    "make_reference_agent": ("magrid.agents.references", "make_reference_agent"),
    "MagridInputError": ("magrid.errors", "MagridInputError"),
    "make_gym_env": ("magrid.marl.gym_env", "make_gym_env"),
    "SubstationParallelEnv": ("magrid.marl.parallel_env", "SubstationParallelEnv"),
    "train": ("magrid.runs.trainer", "train"),
    "TrainConfig": ("magrid.config", "TrainConfig"),
    "train_config": ("magrid.config", "train_config"),
    "compare": ("magrid.experiments.runner", "compare"),
    "ExperimentSpec": ("magrid.experiments.runner", "ExperimentSpec"),
    "run_experiment": ("magrid.experiments.runner", "run_experiment"),
    "write_report": ("magrid.experiments.report", "write_report"),
    "RunDir": ("magrid.runs.rundir", "RunDir"),
    "load_encoder": ("magrid.runs.rundir", "load_encoder"),
    "export_run": ("magrid.runs.export", "export_run"),
    "l2rpn_scores": ("magrid.evaluation.scores", "l2rpn_scores"),
}

__all__ = ["__version__", *_API]


_SUBPACKAGES = (
    "agents",
    "algos",
    "cli",
    "evaluation",
    "experiments",
    "grid",
    "inspect",
    "llm",
    "marl",
    "nn",
    "runs",
)


def __getattr__(name: str) -> Any:
    import importlib

    if name in _API:
        module, attr = _API[name]
        return getattr(importlib.import_module(module), attr)
    if name in _SUBPACKAGES:
        return importlib.import_module(f"magrid.{name}")
    raise AttributeError(f"module 'magrid' has no attribute {name!r}")
