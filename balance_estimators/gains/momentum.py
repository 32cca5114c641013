"""Momentum gains Gm and Go for general 2D and 3D mechanisms, eqs. (5.5)–(5.9).

For a unit actuator impulse ``ιa`` (``‖ιa‖ = 1``), using ``Δq̇a = H̄aa⁻¹ ιa`` (section 5.1):

* linear momentum gain matrix ``Gma = [H̄xa; H̄ya] H̄aa⁻¹ = m Gva H̄aa⁻¹`` (1/m), eq. (5.8);
* angular momentum gain matrix ``Goa = c̃ H̄0a H̄aa⁻¹ = m |c|² Gωa H̄aa⁻¹``
  (dimensionless), eq. (5.9) -- defined everywhere, also at ``|c| = 0``.

In 2D the planar gains (5.6) are the x row of Gma and the z row of Goa. For the 2-link
planar IP the ratio ``Δq̇2/ι2 = 1/H̄22 = H11/det(H)`` of section 2.4.2 appears.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_estimators.gains._linalg import right_solve, skew
from balance_estimators.gains.hbar import HBar

__all__ = ["MomentumGains", "momentum_gains"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class MomentumGains:
    """Momentum gain matrices for N poses.

    Attributes:
        Gm: (N, 2, na) in 3D (rows x, y) or (N, 1, na) in 2D (row x), 1/m.
        Go: (N, 3, na) in 3D (about x, y, z) or (N, 1, na) in 2D (about z), dimensionless.
    """

    Gm: FloatArray
    Go: FloatArray


def momentum_gains(hb: HBar) -> MomentumGains:
    """Gma (5.8) and Goa (5.9) for every pose of ``hb``."""
    L = right_solve(hb.H0a, hb.Haa)  # Δl per unit impulse, eq. (5.7)
    Go_full = skew(hb.c) @ L
    if hb.planar:
        return MomentumGains(Gm=L[:, 0:1], Go=Go_full[:, 2:3])
    return MomentumGains(Gm=L[:, 0:2], Go=Go_full)
