"""The built wheel works outside the checkout: it carries ``configs/`` (grids, presets, variants) and the
shipped action sets, read through importlib.resources, so ``pip install magrid`` (or an exported
submission on a machine with magrid from the wheel) runs ``magrid envs`` and an evaluation.

The fresh virtual environment gets magrid from the wheel only; its dependencies (torch, grid2op, ...)
come from this test's environment through a path entry, since installing them again would take
minutes and gigabytes.  That entry does not process the checkout's editable-install hook, so nothing
of the checkout is importable there (the test checks where magrid was imported from).
"""

from __future__ import annotations

import os
import site
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("wheel")
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation", "-q", "-w",
         str(work / "dist")],
        check=True, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    wheel = next((work / "dist").glob("magrid-*.whl"))
    venv = work / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    python = venv / "bin" / "python"
    purelib = Path(
        subprocess.run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
            check=True, capture_output=True, text=True,
        ).stdout.strip()
    )  # fmt: skip
    # this environment's packages as a plain path entry (after the venv's own site-packages)
    deps = [p for p in {*site.getsitepackages(), sysconfig.get_paths()["purelib"]} if Path(p).is_dir()]
    (purelib / "magrid_test_deps.pth").write_text("\n".join(sorted(deps)) + "\n")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(purelib), str(wheel)],
        check=True, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    return python


def run_outside(python: Path, tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MAGRID_CONFIGS", "PYTHONPATH")}
    env["MAGRID_CACHE"] = str(tmp_path / "cache")
    return subprocess.run(
        [str(python), *args], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )


def test_the_wheel_carries_configs_and_runs_outside_the_checkout(installed, tmp_path):
    where = run_outside(
        installed,
        tmp_path,
        "-c",
        "import magrid, magrid.config as c; print(magrid.__file__); print(c.CONFIG_DIR)",
    )
    assert where.returncode == 0, where.stderr
    module, configs = where.stdout.split()
    assert not Path(module).is_relative_to(ROOT) and not Path(configs).is_relative_to(ROOT)
    assert (Path(configs) / "grids.yaml").is_file() and (Path(configs) / "presets" / "cpu.yaml").is_file()

    envs = run_outside(installed, tmp_path, "-m", "magrid.cli", "envs")
    assert envs.returncode == 0, envs.stderr
    assert "ieee36" in envs.stdout and "ieee118" in envs.stdout

    evaluation = run_outside(
        installed, tmp_path, "-m", "magrid.cli", "evaluate", "--env", "ieee14", "--agent", "do-nothing",
        "--episodes", "1", "--max-steps", "20", "--out", str(tmp_path / "eval"),
    )  # fmt: skip
    assert evaluation.returncode == 0, evaluation.stderr
    assert (tmp_path / "eval" / "results.json").is_file()
