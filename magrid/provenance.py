"""Where a results file came from: magrid version, git commit, command line, library versions.

Every ``results.json`` (``magrid evaluate --out``, experiment folders) carries this block, so numbers
found in a folder months later can be traced to the code and the command that made them.  The git
commit is read only when magrid runs from a git checkout (an installed wheel has none); ``dirty``
says whether tracked files differed from that commit.
"""

from __future__ import annotations

import platform
import shlex
import subprocess
import sys
import time
from functools import lru_cache
from pathlib import Path
from typing import Any

from magrid.version import __version__

SOURCE_ROOT = Path(__file__).resolve().parents[1]


@lru_cache(maxsize=1)
def git_state() -> tuple[str | None, bool | None]:
    """(commit, dirty) of the checkout magrid runs from, or (None, None) outside one."""
    if not (SOURCE_ROOT / ".git").exists():
        return None, None

    def git(*args: str) -> str | None:
        try:
            # --no-optional-locks: reading must never take the index lock of a checkout in use
            done = subprocess.run(
                ["git", "--no-optional-locks", "-C", str(SOURCE_ROOT), *args],
                capture_output=True,
                text=True,
                timeout=10,
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return done.stdout.strip() if done.returncode == 0 else None

    commit = git("rev-parse", "HEAD")
    if commit is None:
        return None, None
    status = git("status", "--porcelain", "--untracked-files=no")
    return commit, (bool(status) if status is not None else None)


def command_line(argv: list[str] | None = None) -> str:
    """The command as the user would type it (``python -m magrid.cli ...`` shown as ``magrid ...``)."""
    argv = list(sys.argv if argv is None else argv)
    if not argv:
        return ""
    head = Path(argv[0]).name
    if head in ("cli.py", "__main__.py") or head == "magrid":
        head = "magrid"
    return shlex.join([head, *argv[1:]])


def _version(package: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(package)
    except PackageNotFoundError:
        return None


def provenance() -> dict[str, Any]:
    """The provenance block of a results file (see the module docstring)."""
    import grid2op

    commit, dirty = git_state()
    return {
        "magrid_version": __version__,
        "git_commit": commit,
        "git_dirty": dirty,
        "command": command_line(),
        "python": platform.python_version(),
        "grid2op_version": grid2op.__version__,
        "lightsim2grid_version": _version("lightsim2grid"),
        "torch_version": _version("torch"),
        "numpy_version": _version("numpy"),
        "written_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
