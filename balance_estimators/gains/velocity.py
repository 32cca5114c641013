"""Velocity gains Gv and Gω in 2D and 3D, eqs. (2.11)–(2.14) and (5.3)–(5.4).

For a unit actuated velocity step ``Δq̇a`` (``‖Δq̇a‖ = 1``):

* linear velocity gain matrix ``Gva = (1/m) [H̄xa; H̄ya]`` (m), eq. (5.4);
* angular velocity gain matrix ``Gωa = c̃ H̄0a / (m |c|²)`` (dimensionless), eq. (5.4).

In 2D (thesis x–y plane, y up) the scalar gains of [27] are the x row of Gva and the z row
of Gωa (section 2.4.1). Gω is undefined at ``|c| = 0``: those poses get ``inf`` entries and
``singular = True`` instead of an exception.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_estimators.gains._linalg import c_squared, fill_singular, inv_or_inf, skew
from balance_estimators.gains.hbar import HBar

__all__ = ["VelocityGains", "velocity_gains"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class VelocityGains:
    """Velocity gain matrices for N poses.

    Attributes:
        Gv: (N, 2, na) in 3D (rows x, y) or (N, 1, na) in 2D (row x), m per rad/s·s.
        Gw: (N, 3, na) in 3D (about x, y, z) or (N, 1, na) in 2D (about z), dimensionless.
        singular: (N,) True where ``|c| = 0`` (Gω rows are ``inf`` there).
    """

    Gv: FloatArray
    Gw: FloatArray
    singular: NDArray[np.bool_]


def velocity_gains(hb: HBar) -> VelocityGains:
    """Gva and Gωa of eq. (5.4) (equivalently (2.14)) for every pose of ``hb``."""
    Gv_full = hb.H0a / hb.mass
    c2, singular = c_squared(hb.c)
    factor = np.where(singular, 0.0, inv_or_inf(c2, singular) / hb.mass)
    Gw_full = skew(hb.c) @ hb.H0a * factor[:, None, None]
    Gw_full = fill_singular(Gw_full, singular)
    if hb.planar:
        return VelocityGains(Gv=Gv_full[:, 0:1], Gw=Gw_full[:, 2:3], singular=singular)
    return VelocityGains(Gv=Gv_full[:, 0:2], Gw=Gw_full, singular=singular)
