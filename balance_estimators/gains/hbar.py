"""H-bar notation, eq. (5.1): ``H̄βα = Hβα − Hβp Hpp⁻¹ Hpα``.

With ``p`` the passive contact joints and ``a`` the actuated joints, the two H-bar blocks
the gains need are

* ``H̄0a`` -- virtual rows (eq. 2.12/5.2): ``Δl = m Δv_C = H̄0a Δq̇a`` (kg·m);
* ``H̄aa`` -- actuated rows: ``ιa = H̄aa Δq̇a`` (kg·m²), always invertible (section 5.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_estimators.gains.tree import ImpulseTerms

__all__ = ["HBar", "hbar", "hbar_block"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class HBar:
    """Batched H-bar blocks and the contact-to-COM vector for N poses.

    Attributes:
        H0a: (N, 3, na) ``H̄0a`` of eq. (5.2) (kg·m).
        Haa: (N, na, na) ``H̄aa`` of section 5.1 (kg·m²).
        c: (N, 3) contact-to-COM vector (m).
        mass: total mass m (kg).
        planar: True for 2D mechanisms (x–y plane, y up, rotation about z).
    """

    H0a: FloatArray
    Haa: FloatArray
    c: FloatArray
    mass: float
    planar: bool

    @property
    def n_poses(self) -> int:
        """Number of poses N."""
        return int(self.H0a.shape[0])

    @property
    def na(self) -> int:
        """Number of actuated joints."""
        return int(self.H0a.shape[2])


def hbar_block(
    H: FloatArray, beta: slice | list[int], alpha: slice | list[int], passive: slice | list[int]
) -> FloatArray:
    """One H-bar block of eq. (5.1) from a (…, n, n) augmented inertia matrix ``H'``.

    Args:
        H: (…, n, n) augmented joint-space inertia matrix.
        beta: row index set β.
        alpha: column index set α (a subset of the actuated joints).
        passive: the passive joint indices p.
    """
    H = np.asarray(H, dtype=np.float64)
    Hba = H[..., beta, :][..., alpha]
    Hbp = H[..., beta, :][..., passive]
    Hpp = H[..., passive, :][..., passive]
    Hpa = H[..., passive, :][..., alpha]
    return np.asarray(Hba - Hbp @ np.linalg.solve(Hpp, Hpa))


def hbar(terms: ImpulseTerms) -> HBar:
    """``H̄0a`` and ``H̄aa`` (eq. 5.1) of every pose in ``terms``, batched."""
    p = terms.n_passive
    H = terms.H
    Hpp = H[:, :p, :p]
    Hpa = H[:, :p, p:]
    # Hpp⁻¹ Hpa; in 2D Hpp = H11 is a scalar (section 5.1)
    X: FloatArray = np.asarray(Hpa / Hpp if p == 1 else np.linalg.solve(Hpp, Hpa))
    H0a = terms.H0[:, :, p:] - terms.H0[:, :, :p] @ X
    Haa = H[:, p:, p:] - H[:, p:, :p] @ X
    Haa = 0.5 * (Haa + Haa.transpose(0, 2, 1))
    return HBar(H0a=H0a, Haa=Haa, c=terms.c, mass=terms.mass, planar=terms.planar)
