"""The run logger: SB3's output formats, made to continue where a checkpoint left off.

SB3's ``configure`` opens ``progress.csv`` and ``progress.json`` afresh, so a
resumed run loses every row written before its checkpoint, and its TensorBoard
writer adds events after those of the killed run.  :func:`configure_logger`
takes the checkpoint's step instead: rows (and events) up to that step are
kept, the ones the killed run wrote after it are dropped, and the resumed run
writes them again.  Every row carries ``time/total_timesteps``, the key the
trimming reads.  CSV columns are added in sorted order (SB3's order follows a
set, so it changes with the process's hash seed), so that two runs that log the
same values write the same file.
"""

from __future__ import annotations

import csv
import io
import json
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.logger import (
    HumanOutputFormat,
    JSONOutputFormat,
    KVWriter,
    Logger,
    TensorBoardOutputFormat,
    filter_excluded_keys,
)

from troupe_baselines.common.io import atomic_write_bytes

STEP_KEY = "time/total_timesteps"
LOG_FORMATS = ("stdout", "csv", "json", "log", "tensorboard")


def _kept(rows: list[dict[str, Any]], resume_step: int) -> list[dict[str, Any]]:
    """The rows written up to ``resume_step``: the longest prefix whose step does not pass it."""
    kept = []
    for row in rows:
        step = row.get(STEP_KEY)
        if step not in (None, "") and float(step) > resume_step:
            break
        kept.append(row)
    return kept


def _cell(value: Any) -> str:
    """A CSV cell: numbers in full precision whatever their type (a float32 and its float read back the same)."""
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


class ProgressCSV(KVWriter):
    """``progress.csv``: one row per dump, a column per key (new keys rewrite the file with the wider header)."""

    def __init__(self, path: str | Path, resume_step: int | None = None) -> None:
        self.path = Path(path)
        self.keys: list[str] = []
        self.rows: list[dict[str, str]] = []
        if resume_step is not None and self.path.exists():
            with open(self.path, newline="") as fh:
                reader = csv.DictReader(fh)
                self.keys = list(reader.fieldnames or [])
                self.rows = _kept(list(reader), resume_step)
        self._rewrite()

    def _line(self, row: dict[str, str]) -> str:
        out = io.StringIO()
        csv.writer(out, lineterminator="\n").writerow([row.get(k, "") for k in self.keys])
        return out.getvalue()

    def _rewrite(self) -> None:
        header = self._line(dict(zip(self.keys, self.keys))) if self.keys else ""
        atomic_write_bytes(self.path, (header + "".join(self._line(r) for r in self.rows)).encode())

    def write(self, key_values: dict[str, Any], key_excluded: dict[str, tuple[str, ...]], step: int = 0) -> None:
        row = {k: _cell(v) for k, v in filter_excluded_keys(key_values, key_excluded, "csv").items()}
        self.rows.append(row)
        new = sorted(set(row) - set(self.keys))
        if new:
            self.keys.extend(new)
            self._rewrite()
        else:
            with open(self.path, "a", newline="") as fh:
                fh.write(self._line(row))

    def close(self) -> None:
        return None


def _trim_json_lines(path: Path, resume_step: int) -> None:
    if path.exists():
        rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        atomic_write_bytes(path, "".join(json.dumps(r) + "\n" for r in _kept(rows, resume_step)).encode())


def make_output_format(name: str, folder: Path, resume_step: int | None = None) -> KVWriter:
    """One output format by SB3's name; ``resume_step`` continues the files of a killed run."""
    if name == "stdout":
        return HumanOutputFormat(sys.stdout)
    if name == "log":
        return HumanOutputFormat(open(folder / "log.txt", "w" if resume_step is None else "a"))
    if name == "json":
        path = folder / "progress.json"
        if resume_step is not None:
            _trim_json_lines(path, resume_step)
        fmt = JSONOutputFormat.__new__(JSONOutputFormat)
        fmt.file = open(path, "w" if resume_step is None else "a")
        return fmt
    if name == "csv":
        return ProgressCSV(folder / "progress.csv", resume_step)
    if name == "tensorboard":
        from torch.utils.tensorboard import SummaryWriter  # checked by check_log_formats

        fmt = TensorBoardOutputFormat.__new__(TensorBoardOutputFormat)
        # purge_step: TensorBoard hides the killed run's events from that step on
        fmt.writer = SummaryWriter(log_dir=str(folder), purge_step=None if resume_step is None else resume_step + 1)
        fmt._is_closed = False
        return fmt
    raise ValueError(f"unknown log format {name!r}; the formats are {', '.join(LOG_FORMATS)}")


def check_log_formats(names: list[str]) -> None:
    """Refuse unknown formats, and ``tensorboard`` without the tensorboard package, before anything is written."""
    unknown = [n for n in names if n not in LOG_FORMATS]
    if unknown:
        raise ValueError(
            f"unknown log format(s) {', '.join(map(repr, unknown))}; the formats are {', '.join(LOG_FORMATS)}"
        )
    if "tensorboard" in names:
        try:
            from torch.utils.tensorboard import SummaryWriter  # noqa: F401
        except ImportError:
            raise ValueError(
                "the tensorboard log format needs the tensorboard package: pip install tensorboard "
                "(or leave tensorboard out of the log formats)"
            ) from None


def configure_logger(folder: str | Path, formats: list[str], resume_step: int | None = None) -> Logger:
    """A logger writing ``formats`` into ``folder``; with ``resume_step``, continuing a killed run's files."""
    check_log_formats(formats)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return Logger(str(folder), [make_output_format(name, folder, resume_step) for name in formats])


class _BarStream:
    """A text stream that prints whole lines above a tqdm bar (``tqdm.write``), so tables and bar don't mix."""

    def __init__(self, target: Any) -> None:
        self.target, self.pending = target, ""

    def write(self, text: str) -> int:
        from tqdm.auto import tqdm

        lines = (self.pending + text).split("\n")
        self.pending = lines.pop()
        for line in lines:
            tqdm.write(line, file=self.target)
        return len(text)

    def flush(self) -> None:
        self.target.flush()


@contextmanager
def printing_above_bar(logger: Logger) -> Iterator[None]:
    """While a progress bar runs, the logger's terminal tables are printed above it."""
    swapped = []
    for fmt in logger.output_formats:
        if isinstance(fmt, HumanOutputFormat) and fmt.file in (sys.stdout, sys.stderr):
            swapped.append((fmt, fmt.file))
            fmt.file = _BarStream(fmt.file)
    try:
        yield
    finally:
        for fmt, original in swapped:
            fmt.file = original
