"""The error every reader raises for a file it cannot use."""

from __future__ import annotations

import os


class LogFormatError(ValueError):
    """A log file is missing, malformed or empty; the message names the file and the problem."""

    def __init__(self, path: str | os.PathLike[str], problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
