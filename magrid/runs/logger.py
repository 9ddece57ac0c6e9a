"""A run's logs: ``progress.csv`` (one row every ``log_every`` grid steps) and TensorBoard events.

The CSV is appended to across resumes; a resume first cuts it back to the checkpoint's step
(:meth:`RunLogger.truncate`), so rows written after the last checkpoint of a crashed run are not
counted twice.  TensorBoard's ``purge_step`` does the same for the events.
"""

from __future__ import annotations

import csv
import io
from typing import Any

from magrid.io import atomic_write_text
from magrid.runs.rundir import RunDir


class RunLogger:
    """Open while a run trains (:meth:`magrid.runs.trainer.Trainer.run`); log keys with a ``/`` go to
    TensorBoard as well (OmniSafe's ``Metrics/EpCost`` style)."""

    def __init__(self, files: RunDir, step: int) -> None:
        from torch.utils.tensorboard import SummaryWriter  # here: importing it costs a second

        self.board = SummaryWriter(str(files.tensorboard), purge_step=step)
        path = files.progress_file
        self._new = not path.exists() or path.stat().st_size == 0  # stopped before its first row
        self._handle = path.open("a", newline="")
        self._csv: csv.DictWriter | None = None

    def scalars(self, values: dict[str, float], step: int) -> None:
        for key, value in values.items():
            self.board.add_scalar(key, value, step)

    def row(self, row: dict[str, Any], step: int) -> None:
        """One ``progress.csv`` row (flushed: a crash loses none), its ``a/b`` keys to TensorBoard."""
        if self._csv is None:
            self._csv = csv.DictWriter(self._handle, fieldnames=list(row))
            if self._new:
                self._csv.writeheader()
        self._csv.writerow(row)
        self._handle.flush()
        self.scalars({k: v for k, v in row.items() if "/" in k}, step)

    def close(self) -> None:
        self._handle.close()
        self.board.close()

    @staticmethod
    def truncate(files: RunDir, step: int) -> None:
        """Drop ``progress.csv`` rows past ``step`` (written before a hard stop or a crash)."""
        path = files.progress_file
        if not path.exists():
            return
        lines = path.read_text().splitlines(keepends=True)
        if not lines:
            return
        rows = list(csv.DictReader(io.StringIO("".join(lines))))
        keep = [lines[0]] + [
            line for line, row in zip(lines[1:], rows, strict=True) if int(row["step"]) <= step
        ]
        if len(keep) != len(lines):
            atomic_write_text(path, "".join(keep))
