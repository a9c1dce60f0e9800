"""Shared by the repository-level tests: loading a script (a benchmark, an example) as a module."""

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def load_module(path: Path) -> ModuleType:
    """The file at ``path`` (relative: to the repository root) imported as a module named after it."""
    path = ROOT / path
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def load_script():
    """``load_script("benchmarks/seed_groups.py")``: the script as a module, its ``main`` ready to call."""
    return load_module
