"""Fixtures shared by the unit tests."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def load_script():
    """``load(relative_path)``: a script of the repository (under benchmarks/ or docs/,
    which are folders of scripts, not packages) imported as a module from its path."""
    def load(relative: str):
        path = REPO / relative
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module
    return load
