"""Shared fixtures: the bundled shapes and a few hand-made outlines."""

from pathlib import Path

import pytest
from hypothesis import settings

# Property tests explore the same examples on every run, so CI verdicts are reproducible.
settings.register_profile("planargrasp", derandomize=True, print_blob=True)
settings.load_profile("planargrasp")

ROOT = Path(__file__).resolve().parent.parent
SHAPES_DIR = ROOT / "shapes"
SHAPE_SUFFIXES = {".geojson", ".json", ".wkt", ".svg", ".dxf", ".stl", ".obj", ".ply"}
SHAPE_FILES = sorted(p for p in SHAPES_DIR.iterdir() if p.suffix.lower() in SHAPE_SUFFIXES)


@pytest.fixture(params=SHAPE_FILES, ids=[p.name for p in SHAPE_FILES])
def shape_file(request):
    """Every outline bundled in shapes/."""
    return request.param


@pytest.fixture
def square_ring():
    """The square [0, 2]^2, counter-clockwise."""
    return [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)]
