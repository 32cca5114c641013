"""The actuated centroidal momentum matrix ``CĀa``, eqs. (5.15)–(5.16).

Splitting the centroidal momentum matrix ``CA = [CAp CAa]`` (``hC = CA q̇``) into passive
and actuated columns and eliminating ``Δq̇p = −Hpp⁻¹ Hpa Δq̇a``:

``ΔhC = (CAa − CAp Hpp⁻¹ Hpa) Δq̇a = CĀa Δq̇a``               (5.15)

and ``CĀa = Gha(Δq̇a)`` (5.16). Computed here from ``pin.ccrba`` on the contact-rooted
model (no virtual joints); rows are reordered to Featherstone's ``[k; l]``.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from balance_estimators.errors import GainError
from balance_estimators.gains.mechanism import Mechanism, full_crba

__all__ = ["actuated_centroidal_momentum_matrix"]

FloatArray = NDArray[np.float64]


def actuated_centroidal_momentum_matrix(mech: Mechanism, angles: FloatArray) -> FloatArray:
    """``CĀa`` (6, na) of eq. (5.15) at tree joint angles ``angles`` (rad).

    Args:
        mech: a mechanism built with ``virtual=False``.
        angles: (nv,) tree joint angles.
    """
    if mech.n_virtual != 0:
        raise GainError("mechanism: build it with virtual=False for the CMM method")
    model = mech.model
    data = model.createData()
    q = mech.configuration(angles)
    Ag = np.array(pin.ccrba(model, data, q, np.zeros(model.nv)))  # rows [l; k]
    H = full_crba(model, data, q)
    p = mech.n_passive_v
    X = np.linalg.solve(H[:p, :p], H[:p, p:])
    cmm = Ag[:, p:] - Ag[:, :p] @ X
    return np.vstack([cmm[3:], cmm[:3]])
