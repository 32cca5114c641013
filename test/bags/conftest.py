"""Fixtures shared by the bag tests."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator (reproducible random messages)."""
    return np.random.default_rng(20261213)
