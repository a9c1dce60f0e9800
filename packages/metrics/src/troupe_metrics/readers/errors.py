"""The error every reader raises for a file it cannot use, and the warning for a run found twice."""

from __future__ import annotations

import os


class LogFormatError(ValueError):
    """A log file is missing, malformed or empty; the message names the file and the problem."""

    def __init__(self, path: str | os.PathLike[str], problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class DroppedInputWarning(UserWarning):
    """A log the readers leave out, or a curve without a single number; the message names the path and why."""


class DuplicateRunWarning(UserWarning):
    """Two runs have the same algorithm, task, seed and configuration; :func:`load_runs` keeps one."""
