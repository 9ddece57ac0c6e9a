"""magrid: safe, LLM-guided, multi-agent reinforcement learning of power-grid topology control.

The Python API mirrors the command line (``magrid.train``, ``magrid.evaluate``, ...); names are
imported lazily so that ``import magrid`` stays fast.  The modules behind the two verbs are
``magrid.training`` and ``magrid.evaluation``: a submodule named ``train`` would shadow the function.
See the README for a tour.
"""

from __future__ import annotations

import warnings
from typing import Any

__version__ = "0.1.0"

# grid2op warns at import about optional accelerators (numba) that lightsim2grid does not need, and
# its imports replace the warning filters, so a filter set here beforehand is lost: import it once,
# quietly, before anything else does.
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    import grid2op
    import grid2op.Backend  # noqa: F401

_API = {
    "evaluate": ("magrid.evaluation", "evaluate"),
    "EvalConfig": ("magrid.config", "EvalConfig"),
    "GridConfig": ("magrid.config", "GridConfig"),
    "resolve_grid": ("magrid.grid.make", "resolve_grid"),
    "make_env": ("magrid.grid.make", "make_env"),
    "load_action_sets": ("magrid.grid.actions", "load_action_sets"),
    "ActionSets": ("magrid.grid.actions", "ActionSets"),
    "SafetyModel": ("magrid.grid.safety", "SafetyModel"),
    "PaperReward": ("magrid.grid.reward", "PaperReward"),
    "make_reference_agent": ("magrid.agents.references", "make_reference_agent"),
    "MagridInputError": ("magrid.errors", "MagridInputError"),
    "make_gym_env": ("magrid.gym_env", "make_gym_env"),
    "SubstationParallelEnv": ("magrid.marl.parallel_env", "SubstationParallelEnv"),
    "train": ("magrid.training", "train"),
    "TrainConfig": ("magrid.config", "TrainConfig"),
    "train_config": ("magrid.config", "train_config"),
    "compare": ("magrid.experiments", "compare"),
    "ExperimentSpec": ("magrid.experiments", "ExperimentSpec"),
    "run_experiment": ("magrid.experiments", "run_experiment"),
    "write_report": ("magrid.report", "write_report"),
    "export_run": ("magrid.export", "export_run"),
    "l2rpn_scores": ("magrid.scores", "l2rpn_scores"),
}

__all__ = ["__version__", *_API]


_SUBPACKAGES = ("agents", "algos", "grid", "llm", "marl", "nn")


def __getattr__(name: str) -> Any:
    import importlib

    if name in _API:
        module, attr = _API[name]
        return getattr(importlib.import_module(module), attr)
    if name in _SUBPACKAGES:
        return importlib.import_module(f"magrid.{name}")
    raise AttributeError(f"module 'magrid' has no attribute {name!r}")
