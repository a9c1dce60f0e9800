"""Rewrite the hyperparameter table of packages/baselines/README.md from the algorithms' config dataclasses.

    python tools/hyperparameter_table.py

The table lies between the markers ``TABLE_START`` and ``TABLE_END`` of
``troupe_baselines.common.config``; a test checks that it is up to date.
"""

from __future__ import annotations

from pathlib import Path

from troupe_baselines import ALGORITHMS
from troupe_baselines.common.config import TABLE_END, TABLE_START, defaults_table

README = Path(__file__).parents[1] / "packages" / "baselines" / "README.md"

if __name__ == "__main__":
    text = README.read_text()
    start, end = text.index(TABLE_START) + len(TABLE_START), text.index(TABLE_END)
    README.write_text(text[:start] + "\n" + defaults_table(ALGORITHMS) + "\n" + text[end:])
    print(f"rewrote the table in {README}")
