"""Atomic file writes (nothing half-written survives a crash or Ctrl-C), guarded reads, and pool
workers that stop with the process that started them (no unseen second writer of a folder).

The guards check output folders and checkpoints up front (run folders: :mod:`magrid.runs.rundir`),
so that bad input is one line before any work starts rather than a traceback after it.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

from magrid.errors import MagridInputError


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` that replaces it only once the block has written it whole.

    The temporary name keeps ``path``'s suffix (``numpy.savez`` would otherwise append ``.npz``).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.tmp{path.suffix}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_text(path: str | Path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def check_output_dir(path: str | Path, flag: str) -> Path:
    """Refuse an output folder that cannot be written, before any work starts.

    A long evaluation or training run that only fails when it writes its results loses all of its
    work, so every command checks its output folders first: an existing file where a folder is
    expected, a file among its would-be parents, or a place this user may not write is a one-line
    :class:`~magrid.errors.MagridInputError`.  Nothing is created here.
    """
    path = Path(path).expanduser()
    if path.exists() and not path.is_dir():
        raise MagridInputError(f"{flag} {path}: is an existing file; give a folder (new or existing)")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise MagridInputError(f"{flag} {path}: {parent} is a file, so the folder cannot be made")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise MagridInputError(f"{flag} {path}: {parent} is not writable by this user")
    return path


def load_checkpoint(path: str | Path, what: str) -> dict:
    """``torch.load`` of a magrid checkpoint; a truncated or corrupt file is a one-line input error.

    torch raises a dozen exception types on a bad file (a zip without central directory, a broken
    pickle, an EOF) with a long traceback; a user only needs to know which file is bad.
    """
    import torch  # here, not at the top: most commands never read a checkpoint

    path = Path(path)
    if not path.is_file():
        raise MagridInputError(f"{what}: no checkpoint at {path} (the run has not written one yet)")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as error:  # any failure to read means the same thing to the user
        reason = (str(error).splitlines() or [error.__class__.__name__])[0].split(". ")[0][:100]
        raise MagridInputError(
            f"{what}: checkpoint {path} is truncated or corrupt ({reason}); "
            "restore it, or resume from an earlier copy"
        ) from None
    if not isinstance(state, dict) or "learner" not in state:
        raise MagridInputError(f"{what}: {path} is not a magrid checkpoint (no learner state)")
    return state


_PARENT: int | None = None  # in a pool worker: the process that started it (stop_with_parent)
_IN_JOB = threading.Event()  # a job of unless_orphaned is under way
Job = TypeVar("Job")


def orphaned() -> bool:
    """In a pool worker started with :func:`stop_with_parent`: whether its parent is gone (no pool
    will ever collect a result).  A training run asks between decision steps and stops as on Ctrl-C."""
    return _PARENT is not None and os.getppid() != _PARENT


def stop_with_parent(parent: int, grace: float = 120.0, every: float = 1.0) -> None:
    """A pool worker's initializer: stop when the process that started it (``parent``) is gone.

    A killed ``magrid compare`` (SIGTERM, SIGKILL, the out-of-memory killer) leaves its spawned
    workers running: they go on with the jobs already queued to them, unseen, into the run folders a
    rerun of the same command writes too -- two writers of one run.  Here an orphaned worker starts
    no further job (:func:`unless_orphaned`); a training run under way sees :func:`orphaned` at its
    next decision step, checkpoints and ends, and the worker leaves with it; any other job is cut
    after ``grace`` seconds (0: at once, for workers whose results are written whole or by the
    parent).  No signal is sent: a run already stopping on SIGTERM would take a second one as
    "leave now, without a checkpoint".
    """
    global _PARENT
    _PARENT = parent

    def watch() -> None:
        while not orphaned():
            time.sleep(every)
        if grace > 0 and _IN_JOB.is_set():
            time.sleep(grace)
        os._exit(1)

    threading.Thread(target=watch, name="stop-with-parent", daemon=True).start()


def unless_orphaned(fn: Callable[[Job], Any], job: Job) -> Any:
    """``fn(job)`` in a pool worker whose parent is alive (:func:`stop_with_parent`); an orphaned
    worker starts no job and leaves as soon as the one under way has ended (no pool collects it)."""
    if orphaned():
        os._exit(1)
    _IN_JOB.set()
    try:
        return fn(job)
    finally:
        if orphaned():
            os._exit(1)
        _IN_JOB.clear()
