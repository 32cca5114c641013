"""Shared fixtures for the gain tests: random trees and the built-in families."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from balance_estimators.gains.families import FAMILIES, Family, get_family


def _random_design(family: Family, rng: np.random.Generator) -> np.ndarray:
    x = family.lower + rng.uniform(0.05, 0.95, family.n_parameters) * (family.upper - family.lower)
    return family.repair(x)


@pytest.fixture
def random_design() -> Callable[[Family, np.random.Generator], np.ndarray]:
    """A function drawing a random feasible design inside a family's bounds."""
    return _random_design


@pytest.fixture(params=sorted(FAMILIES))
def family(request: pytest.FixtureRequest) -> Family:
    """Every built-in family."""
    return get_family(request.param)
