"""A training run's folder: the one home of its file names and of reading them back.

``runs/<method>-<grid>/seed-<n>-<time>/`` holds ``config.yaml`` (the dump of the run's
:class:`~magrid.config.TrainConfig`: it reproduces the run), ``progress.csv`` and TensorBoard events in
``tb/``, ``checkpoints/last.pt`` (everything a resume needs) and, with evaluation during training,
``checkpoints/best.pt`` and ``evaluations.csv``; ``summary.json`` says whether the run finished,
trained and refined; ``refinements.jsonl`` is the refiner's audit (:mod:`magrid.llm.refiner`).  An
exported submission (:mod:`magrid.runs.export`) is a run folder too, with its ``actions.npz``.

Every module that reads or writes one of these files asks a :class:`RunDir` for its path, so a name
is spelled once.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from magrid.config import TrainConfig, load_yaml, validated
from magrid.errors import MagridInputError
from magrid.grid.datasets import resolve_grid
from magrid.io import load_checkpoint
from magrid.llm.refiner import AUDIT_FILE
from magrid.nn.encoder import EncoderConfig, GridEncoder

CHECKPOINTS = {"last": "checkpoints/last.pt", "best": "checkpoints/best.pt"}


@dataclass(frozen=True)
class RunDir:
    """The folder of one training run (or an exported submission)."""

    path: Path

    def __init__(self, path: str | Path) -> None:
        object.__setattr__(self, "path", Path(path).expanduser())

    def __fspath__(self) -> str:
        return str(self.path)

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    # -- names ---------------------------------------------------------------------------------------
    @property
    def config_file(self) -> Path:
        return self.path / "config.yaml"

    @property
    def progress_file(self) -> Path:
        return self.path / "progress.csv"

    @property
    def tensorboard(self) -> Path:
        return self.path / "tb"

    @property
    def last(self) -> Path:
        return self.path / CHECKPOINTS["last"]

    @property
    def best(self) -> Path:
        return self.path / CHECKPOINTS["best"]

    @property
    def summary_file(self) -> Path:
        return self.path / "summary.json"

    @property
    def evaluations_file(self) -> Path:
        return self.path / "evaluations.csv"

    @property
    def refinements_file(self) -> Path:
        return self.path / AUDIT_FILE

    @property
    def exported_actions(self) -> Path:
        """``actions.npz``: the action sets an exported submission carries (else the grid's)."""
        return self.path / "actions.npz"

    # -- a new run -----------------------------------------------------------------------------------
    @classmethod
    def new(cls, config: TrainConfig, out: str | Path) -> RunDir:
        """``out/<method>-<grid>/seed-<n>-<time>``: the grid's name, never ``config.grid`` itself (a
        dataset path would be pasted into the folder name)."""
        grid = resolve_grid(config.grid)
        name = grid.name if grid.name not in ("", ".", "..") else Path(grid.dataset).name  # --env .
        stamp = time.strftime("%Y%m%d-%H%M%S")
        return cls(Path(out) / f"{config.method}-{name}" / f"seed-{config.seed}-{stamp}")

    # -- reading -------------------------------------------------------------------------------------
    def is_run(self) -> bool:
        """A run folder with a checkpoint (how ``--agent`` tells a run from an agent's name)."""
        return self.config_file.is_file() and self.last.is_file()

    def checkpoint(self, which: str = "last") -> Path:
        """``checkpoints/last.pt`` or ``checkpoints/best.pt``; a missing one is a one-line error.

        ``best.pt`` exists only when the run evaluated during training (``eval.every`` > 0): it holds
        the learner of the best evaluation so far (most survival steps, then most reward).
        """
        if which not in CHECKPOINTS:
            raise MagridInputError(f"--checkpoint {which}: unknown; valid: {', '.join(CHECKPOINTS)}")
        path = self.path / CHECKPOINTS[which]
        if not path.exists():
            why = "the run evaluated nothing during training (eval.every 0, or no evaluation yet)"
            raise MagridInputError(
                f"--checkpoint {which}: {self.path} has no {path.name}"
                + (f" ({why})" if which == "best" else " (the run has not written one yet)")
            )
        return path

    def checkpoint_digest(self, which: str = "last") -> str:
        """The sha256 of a checkpoint file (its first 16 hex digits): which learner an evaluation played,
        so results kept to be reused (``magrid choose``'s candidates) are not taken for a run trained
        again in the same folder."""
        digest = hashlib.sha256()
        with self.checkpoint(which).open("rb") as stream:
            for block in iter(lambda: stream.read(1 << 20), b""):
                digest.update(block)
        return digest.hexdigest()[:16]

    def config(self) -> TrainConfig:
        """The run's settings (``config.yaml``), validated."""
        if not self.config_file.exists():
            raise MagridInputError(f"{self.path}: not a magrid run folder (no config.yaml)")
        return validated(TrainConfig, load_yaml(self.config_file), f"{self.config_file}")

    def raw_config(self) -> dict[str, Any]:
        """``config.yaml`` as written, unvalidated (an older run's fields are read as they are)."""
        return load_yaml(self.config_file) if self.config_file.exists() else {}

    def summary(self) -> dict[str, Any] | None:
        """``summary.json`` (whether it trained, refined, finished); None for older runs, or while a
        crash left none readable."""
        try:
            return json.loads(self.summary_file.read_text())
        except (OSError, json.JSONDecodeError):
            return None

    def check(self, what: str, need_checkpoint: bool = True) -> RunDir:
        """The whole folder checked before it is used, one line for each way it can be bad: not a
        folder, no or corrupt ``config.yaml`` (bad YAML, values out of range), no checkpoint yet, a
        truncated checkpoint.  Loading the checkpoint costs one extra read, worth it to fail before
        workers start."""
        if not self.path.is_dir():
            raise MagridInputError(
                f"{what}: {self.path} is not a folder (a run folder runs/<method>-<grid>/seed-...)"
            )
        if not self.config_file.is_file():
            raise MagridInputError(f"{what}: {self.path} is not a magrid run folder (no config.yaml)")
        try:
            data = load_yaml(self.config_file)  # bad YAML or no mapping: already a one-line input error
        except UnicodeDecodeError:
            raise MagridInputError(f"{what}: {self.config_file} is not a text file (corrupt)") from None
        except MagridInputError as error:
            raise MagridInputError(f"{what}: {error}") from None
        validated(TrainConfig, data, f"{what}: {self.config_file}")
        if need_checkpoint:
            load_checkpoint(self.last, what)
        return self

    def encoder(self, map_location: Any = "cpu") -> GridEncoder:
        """The trained shared encoder (from ``checkpoints/last.pt``), ready to reuse.

        It applies to any grid whose graph has the same feature layout (:mod:`magrid.grid.graph`), the
        grid it was trained on or another one: its weights do not depend on the number of nodes or
        edges.
        """
        state = torch.load(self.last, map_location=map_location, weights_only=False)
        weights = {
            k[len("encoder.") :]: v for k, v in state["learner"]["model"].items() if k.startswith("encoder.")
        }
        layer = weights["node_in.0.weight"]
        edge = weights["edge_in.0.weight"]
        convs = sorted({int(k.split(".")[1]) for k in weights if k.startswith("convs.")})
        model = self.raw_config()["model"]
        encoder = GridEncoder(
            EncoderConfig(
                node_dim=layer.shape[1],
                edge_dim=edge.shape[1],
                hidden=layer.shape[0],
                heads=int(model["heads"]),
                layers=len(convs),
                dropout=float(model["dropout"]),
            )
        )
        encoder.load_state_dict(weights)
        return encoder


def load_encoder(run_dir: str | Path, map_location: Any = "cpu") -> GridEncoder:
    """The trained shared encoder of a run folder (:meth:`RunDir.encoder`), for other grid tasks."""
    return RunDir(run_dir).encoder(map_location)
