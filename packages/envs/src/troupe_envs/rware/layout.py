"""Warehouse floor plans: the original's generator and custom layouts from strings."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Layout:
    """``highway[y][x]`` is a corridor cell; every other cell holds a shelf at reset.

    ``goals`` are ``(x, y)`` cells, in the original's order.
    """

    rows: int
    cols: int
    highway: tuple[tuple[bool, ...], ...]
    goals: tuple[tuple[int, int], ...]

    @classmethod
    def generate(cls, shelf_columns: int, shelf_rows: int, column_height: int) -> Layout:
        """The original generator: shelf blocks two wide and ``column_height`` tall.

        Corridors run along every third column and after every block of rows; the
        bottom row holds the two goals below the middle, and the two middle
        columns near the goals stay free for queueing.
        """
        rows = (column_height + 1) * shelf_rows + 2
        cols = 3 * shelf_columns + 1

        def is_highway(x: int, y: int) -> bool:
            return (
                x % 3 == 0
                or y % (column_height + 1) == 0
                or y == rows - 1
                or (y > rows - (column_height + 3) and x in (cols // 2 - 1, cols // 2))
            )

        highway = tuple(tuple(is_highway(x, y) for x in range(cols)) for y in range(rows))
        goals = ((cols // 2 - 1, rows - 1), (cols // 2, rows - 1))
        return cls(rows, cols, highway, goals)

    @classmethod
    def parse(cls, text: str) -> Layout:
        """Rows of ``x`` (shelf), ``.`` (corridor) and ``g`` (goal); spaces are ignored."""
        lines = [line.replace(" ", "") for line in text.strip().splitlines()]
        if not lines or not lines[0]:
            raise ValueError("layout is empty; give rows of 'x' (shelf), '.' (corridor) and 'g' (goal)")
        width = len(lines[0])
        highway, goals = [], []
        for y, line in enumerate(lines):
            if len(line) != width:
                raise ValueError(f"layout must be rectangular: row {y} has {len(line)} cells, row 0 has {width}")
            row = []
            for x, char in enumerate(line.lower()):
                if char not in "xg.":
                    raise ValueError(f"layout row {y} column {x}: {char!r} is not 'x', '.' or 'g'")
                if char == "g":
                    goals.append((x, y))
                row.append(char != "x")
            highway.append(tuple(row))
        if not goals:
            raise ValueError("layout needs at least one goal cell 'g'")
        return cls(len(lines), width, tuple(highway), tuple(goals))

    @property
    def shelf_cells(self) -> list[tuple[int, int]]:
        """``(x, y)`` of the shelves at reset, row-major (the original's shelf order)."""
        return [(x, y) for y in range(self.rows) for x in range(self.cols) if not self.highway[y][x]]

    def __str__(self) -> str:
        goals = set(self.goals)
        return "\n".join(
            "".join("g" if (x, y) in goals else "." if self.highway[y][x] else "x" for x in range(self.cols))
            for y in range(self.rows)
        )
