"""The spatial gain Gh and its gain matrices, eqs. (5.10)–(5.14).

With the contact as reference point and ``Δk0 = 0`` (passive contact), the spatial gain is
the change of centroidal momentum ``Gh = ΔhC = CX̃*0 [0; Δl] = [Gk; Gl]`` (5.10), angular
part first (Featherstone's order):

* unit velocity step: ``Gha(Δq̇a) = [c̃ᵀ; 1] H̄0a`` (5.14), with ``Gk = c̃ᵀ H̄0a`` and
  ``Gl = H̄0a`` (5.13);
* unit impulse: ``Gha(ιa) = Gha(Δq̇a) H̄aa⁻¹`` (5.14).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_estimators.gains._linalg import right_solve, skew
from balance_estimators.gains.hbar import HBar

__all__ = ["SpatialGains", "spatial_gain_matrix", "spatial_gains"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class SpatialGains:
    """Spatial gain matrices for N poses, rows ``[k_x k_y k_z l_x l_y l_z]``.

    Attributes:
        velocity: (N, 6, na) ``Gha(Δq̇a)``, eq. (5.14): k rows in N·m·s per rad/s (kg·m²),
            l rows in N·s per rad/s (kg·m).
        impulse: (N, 6, na) ``Gha(ιa)``, eq. (5.14): k rows dimensionless (N·m·s per N·m·s
            of joint impulse; the k rows are −Go), l rows in 1/m (N·s per N·m·s).
    """

    velocity: FloatArray
    impulse: FloatArray


def spatial_gain_matrix(hb: HBar) -> FloatArray:
    """``Gha(Δq̇a) = [c̃ᵀ; 1] H̄0a`` (eq. 5.14), (N, 6, na)."""
    ct = skew(hb.c).transpose(0, 2, 1)
    return np.concatenate([ct @ hb.H0a, hb.H0a], axis=1)


def spatial_gains(hb: HBar) -> SpatialGains:
    """Both spatial gain matrices of eq. (5.14)."""
    Ghv = spatial_gain_matrix(hb)
    return SpatialGains(velocity=Ghv, impulse=right_solve(Ghv, hb.Haa))
