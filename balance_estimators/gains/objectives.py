"""Pose-specific and global gain objectives, eqs. (5.20)–(5.30).

The pose-specific objective is the weighted induced matrix norm (5.30)

``J_W(q, x) = max ‖W_G G_a u_a‖ s.t. ‖W_a u_a‖ = 1  =  ‖W_G G_a W_a⁻¹‖``

with the 1-, 2- or ∞-norm. For a one-row gain (the planar gains) the induced 1-norm is the
vector ∞-norm and vice versa, as in eq. (5.26); the 2-norm is the vector 2-norm (5.28).
The global objective aggregates the poses: the mean (5.20), or the min / median discussed
in section 6.1.7. Singular poses (``inf`` gain) give ``inf`` and are flagged, never raise.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import GainError

__all__ = [
    "AGGREGATES",
    "NORMS",
    "Aggregate",
    "Norm",
    "aggregate_objective",
    "check_weight",
    "induced_norm",
    "pose_objectives",
]

FloatArray = NDArray[np.float64]
Norm = Literal["1", "2", "inf"]
Aggregate = Literal["mean", "min", "median"]
NORMS: tuple[str, ...] = ("1", "2", "inf")
AGGREGATES: tuple[str, ...] = ("mean", "min", "median")


def check_norm(norm: str | int | float) -> Norm:
    """Normalise a norm name (``1``, ``2``, ``inf``) or raise :class:`GainError`."""
    key = str(norm).strip().lower()
    key = {"1.0": "1", "2.0": "2", "infinity": "inf", "∞": "inf"}.get(key, key)
    if key not in NORMS:
        raise GainError(f'norm "{norm}" is unknown; expected one of {", ".join(NORMS)}')
    return key  # type: ignore[return-value]


def check_aggregate(aggregate: str) -> Aggregate:
    """Validate the pose aggregate (``mean`` (5.20), ``min``, ``median``)."""
    if aggregate not in AGGREGATES:
        raise GainError(
            f'aggregate "{aggregate}" is unknown; expected one of {", ".join(AGGREGATES)}'
        )
    return aggregate  # type: ignore[return-value]


def check_weight(W: ArrayLike | None, size: int, field: str) -> FloatArray | None:
    """Validate a weight matrix of eq. (5.30): square ``size``×``size``, symmetric positive
    definite. A 1-D array is read as a diagonal, a flat array of ``size²`` as row-major.

    Raises:
        GainError: naming ``field`` when the shape is wrong or W is not SPD.
    """
    if W is None:
        return None
    A = np.asarray(W, dtype=np.float64)
    if A.size == 0:
        return None
    if A.ndim == 1 and A.size == size:
        A = np.diag(A)
    elif A.ndim == 1 and A.size == size * size:
        A = A.reshape(size, size)
    if A.shape != (size, size):
        raise GainError(f"{field}: expected a {size}x{size} matrix (or {size} diagonal entries)")
    if not np.all(np.isfinite(A)) or not np.allclose(A, A.T, rtol=1e-12, atol=1e-12):
        raise GainError(f"{field}: expected a finite symmetric matrix")
    try:
        np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        raise GainError(f"{field}: expected a positive definite matrix") from None
    return A


def induced_norm(M: FloatArray, norm: Norm) -> FloatArray:
    """Batched induced matrix norm of (N, r, n) matrices (eq. 5.29)."""
    if norm == "1":
        return np.asarray(np.abs(M).sum(axis=1).max(axis=1))
    if norm == "inf":
        return np.asarray(np.abs(M).sum(axis=2).max(axis=1))
    r, n = M.shape[1], M.shape[2]
    if r == 1 or n == 1:
        return np.asarray(np.sqrt(np.einsum("nij,nij->n", M, M)))
    if r == 2 or n == 2:  # largest eigenvalue of the 2x2 Gram matrix, closed form
        A = M @ M.transpose(0, 2, 1) if r == 2 else M.transpose(0, 2, 1) @ M
        tr = A[:, 0, 0] + A[:, 1, 1]
        det = A[:, 0, 0] * A[:, 1, 1] - A[:, 0, 1] * A[:, 1, 0]
        disc = np.sqrt(np.maximum(0.25 * tr * tr - det, 0.0))
        return np.asarray(np.sqrt(np.maximum(0.5 * tr + disc, 0.0)))
    return np.asarray(np.linalg.svd(M, compute_uv=False)[:, 0])


def pose_objectives(
    G: FloatArray,
    norm: Norm,
    output_weight: FloatArray | None = None,
    input_weight: FloatArray | None = None,
) -> FloatArray:
    """``J_W = ‖W_G G_a W_a⁻¹‖`` per pose (eq. 5.30); ``inf`` where G is not finite."""
    finite = np.all(np.isfinite(G), axis=(1, 2))
    M = np.where(finite[:, None, None], G, 0.0)
    if output_weight is not None:
        M = output_weight @ M
    if input_weight is not None:
        M = M @ np.linalg.inv(input_weight)
    J = induced_norm(M, norm)
    return np.where(finite, J, np.inf)


def aggregate_objective(per_pose: Sequence[float] | FloatArray, aggregate: Aggregate) -> float:
    """Global objective over the key poses: mean (eq. 5.20), min or median (section 6.1.7)."""
    J = np.asarray(per_pose, dtype=np.float64)
    if J.size == 0:
        raise GainError("poses: expected at least one key pose")
    if aggregate == "mean":
        return float(np.mean(J))
    if aggregate == "min":
        return float(np.min(J))
    return float(np.median(J))
