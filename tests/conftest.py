"""Shared fixtures: paths of the bundled maps, small configurations."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAPS = ROOT / "examples" / "maps"


@pytest.fixture
def maps_dir() -> Path:
    return MAPS
