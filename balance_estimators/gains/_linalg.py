"""Small batched linear-algebra helpers shared by the gain modules (not public API)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: |c|² below this (m²) makes the angular velocity gain singular (eq. 2.11, section 5.2).
SINGULAR_C2 = 1e-24


def skew(c: FloatArray) -> FloatArray:
    """Batched skew-symmetric matrices c̃ with ``c̃ d = c × d`` (eq. A.17), (N, 3, 3)."""
    c = np.atleast_2d(c)
    z = np.zeros(c.shape[0])
    return np.stack(
        [
            np.stack([z, -c[:, 2], c[:, 1]], axis=-1),
            np.stack([c[:, 2], z, -c[:, 0]], axis=-1),
            np.stack([-c[:, 1], c[:, 0], z], axis=-1),
        ],
        axis=1,
    )


def right_solve(G: FloatArray, A: FloatArray) -> FloatArray:
    """``G A⁻¹`` for batched G (N, r, n) and symmetric positive definite A (N, n, n)."""
    return np.asarray(np.linalg.solve(A, G.transpose(0, 2, 1)).transpose(0, 2, 1))


def c_squared(c: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """|c|² per pose and the singular flag ``|c| = 0`` (eq. 2.11)."""
    c2 = np.einsum("ni,ni->n", c, c)
    return c2, c2 <= SINGULAR_C2


def inv_or_inf(x: FloatArray, singular: NDArray[np.bool_]) -> FloatArray:
    """``1/x`` where not singular, ``inf`` where singular (no division warnings)."""
    out = np.full_like(x, np.inf)
    np.divide(1.0, x, out=out, where=~singular)
    return out


def fill_singular(G: FloatArray, singular: NDArray[np.bool_]) -> FloatArray:
    """Set the gain matrices of singular poses to +inf (documented behaviour)."""
    if np.any(singular):
        G = G.copy()
        G[singular] = np.inf
    return G
