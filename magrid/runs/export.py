"""``magrid export RUN DIR``: a trained run as an L2RPN-style submission folder.

The folder holds ``__init__.py`` with ``make_agent(env, path)`` (the L2RPN starting-kit convention),
``config.yaml``, the learner (``checkpoints/last.pt``, without the replay buffer) and the action sets
(``actions.npz``), so it loads with no run folder around it and runs under ``grid2op.Runner``.  It
needs the ``magrid`` package where it runs (the folder's ``requirements.txt`` says which version).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import torch

from magrid.errors import MagridInputError
from magrid.grid.datasets import resolve_grid
from magrid.grid.make import make_env
from magrid.io import atomic_path, atomic_write_text, check_output_dir, load_checkpoint
from magrid.runs.policy import run_action_sets
from magrid.runs.rundir import RunDir
from magrid.version import __version__

INIT = '''"""magrid submission: {method} on {grid}, exported from {run}.

L2RPN convention: the evaluation calls ``make_agent(env, path)`` with this folder's path.
"""

from pathlib import Path


def make_agent(env, path=None):
    from magrid.runs.policy import load_policy_agent

    return load_policy_agent(Path(path) if path else Path(__file__).resolve().parent, env)
'''


def export_run(run_dir: str | Path, out: str | Path, checkpoint: str = "last") -> Path:
    """``run_dir`` as a submission folder; ``checkpoint``: its ``last`` or ``best`` learner."""
    run_dir, out = Path(run_dir), Path(out)
    run, exported = RunDir(run_dir), RunDir(out)
    # both paths are checked before anything is built: a bad checkpoint or an output that is a file
    # is one line, not a traceback after the grid was loaded
    run.check(f"export {run_dir}")
    check_output_dir(out, "export DIR")
    if out.exists() and any(out.iterdir()):
        raise MagridInputError(f"export DIR {out}: exists and is not empty; give a new folder")
    config = run.config()
    grid = resolve_grid(config.grid)
    env = make_env(grid)
    sets = run_action_sets(run_dir, env, grid)
    env.close()
    state = load_checkpoint(run.checkpoint(checkpoint), f"export {run_dir}")
    out.mkdir(parents=True, exist_ok=True)
    shutil.copy(run.config_file, exported.config_file)
    with atomic_path(exported.last) as tmp:
        torch.save({"learner": state["learner"]}, tmp)  # no replay buffer: a few MB at most
    sets.save(exported.exported_actions)
    atomic_write_text(
        out / "__init__.py", INIT.format(method=config.method, grid=config.grid, run=run_dir.name)
    )
    atomic_write_text(out / "requirements.txt", f"magrid=={__version__}\n")
    return out
