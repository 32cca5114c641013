"""Key-pose generators for the set Q of section 5.4 (uniform grids, Latin hypercubes)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.stats import qmc

from balance_estimators.errors import GainError

__all__ = ["check_poses", "latin_hypercube", "uniform_grid"]

FloatArray = NDArray[np.float64]


def uniform_grid(lower: ArrayLike, upper: ArrayLike, n: int | Sequence[int]) -> FloatArray:
    """Poses uniformly spanning the box ``[lower, upper]`` (rad), ``n`` points per joint.

    A joint with ``lower == upper`` gets a single value. Returns (∏n_i, d) poses, the first
    joint varying slowest.
    """
    lo = np.asarray(lower, dtype=np.float64)
    hi = np.asarray(upper, dtype=np.float64)
    counts = [int(n)] * lo.size if isinstance(n, int | np.integer) else [int(k) for k in n]
    if len(counts) != lo.size or min(counts) < 1:
        raise GainError(f"poses: expected {lo.size} positive grid counts, got {counts}")
    axes = [
        np.array([0.5 * (lo[i] + hi[i])])
        if counts[i] == 1 or lo[i] == hi[i]
        else np.linspace(lo[i], hi[i], counts[i])
        for i in range(lo.size)
    ]
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1)


def latin_hypercube(lower: ArrayLike, upper: ArrayLike, n: int, seed: int = 0) -> FloatArray:
    """``n`` Latin-hypercube poses in ``[lower, upper]`` (scipy.stats.qmc), seeded."""
    lo = np.asarray(lower, dtype=np.float64)
    hi = np.asarray(upper, dtype=np.float64)
    if n < 1:
        raise GainError(f"poses: expected a positive number of key poses, got {n}")
    sample = qmc.LatinHypercube(d=lo.size, rng=np.random.default_rng(seed)).random(n)
    return np.asarray(lo + sample * (hi - lo))


def check_poses(poses: ArrayLike, dim: int, family: str) -> FloatArray:
    """Validate a (N, dim) pose array (a flat array is read row-major).

    Raises:
        GainError: naming ``poses`` when the dimension is wrong, empty or not finite.
    """
    P = np.asarray(poses, dtype=np.float64)
    if P.ndim == 1:
        if P.size % dim != 0 or P.size == 0:
            raise GainError(
                f'poses: family "{family}" expects poses of dimension {dim}; got {P.size} values'
            )
        P = P.reshape(-1, dim)
    if P.ndim != 2 or P.shape[1] != dim or P.shape[0] == 0:
        raise GainError(
            f'poses: family "{family}" expects an (N, {dim}) array; got shape {P.shape}'
        )
    if not np.all(np.isfinite(P)):
        raise GainError("poses: expected finite joint angles")
    return P
