"""The generalized gain ``G = S_G Gh(Δq̇a) S_a⁻¹``, eqs. (5.17)–(5.18) and Table 5.1.

``S_G = k_G I_G`` selects and scales rows of the spatial gain matrix ``Gha(Δq̇a)``
(rows ``[k_x k_y k_z l_x l_y l_z]``, i.e. ``ê1 … ê6``); ``S_a`` is ``1`` for velocity gains
(input ``ua = Δq̇a``) and ``H̄aa`` for momentum gains (input ``ua = ιa``):

==============================  ==================  ==============  =========
gain                            k_G                 I_G (rows)      S_a
==============================  ==================  ==============  =========
Gh   spatial velocity           1                   ê1..ê6          1
Gw   angular velocity 3D / 2D   −1/(m|c|²)          ê1 ê2 ê3 / ê3   1
Gv   linear velocity 3D / 2D    1/m                 ê4 ê5 / ê4      1
Gh_iota spatial momentum        1                   ê1..ê6          H̄aa
Go   angular momentum 3D / 2D   −1                  ê1 ê2 ê3 / ê3   H̄aa
Gm   linear momentum 3D / 2D    1                   ê4 ê5 / ê4      H̄aa
Gg   vertical velocity (5.11)   1/m                 ê6 / ê5 (2D)    1
Gg_iota vertical momentum (5.12) 1                  ê6 / ê5 (2D)    H̄aa
Gk, Gl (5.13)                   1                   ê1..ê3, ê4..ê6  1
Gk_iota, Gl_iota (5.13)         1                   as above        H̄aa
==============================  ==================  ==============  =========

2D mechanisms live in the thesis's x–y plane (y up, Fig. 2.7b), so their vertical row is
ê5. A gain name may carry a direction suffix selecting rows: ``"Go:xy"`` (the horizontal
components optimized in section 6.3), ``"Gv:x"``, ``"Gw:y"``, ``"Gm:xyz"``; for angular
gains ``x`` means "about x".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from balance_estimators.errors import GainError
from balance_estimators.gains._linalg import c_squared, fill_singular, inv_or_inf, right_solve
from balance_estimators.gains.hbar import HBar
from balance_estimators.gains.spatial import spatial_gain_matrix

__all__ = ["GAIN_NAMES", "GainSpec", "GeneralizedGain", "generalized_gain", "parse_gain"]

FloatArray = NDArray[np.float64]
Scale = Literal["one", "neg_one", "inv_m", "neg_inv_mc2"]

# name -> (kind of rows, k_G, S_a is H̄aa)
_TABLE: dict[str, tuple[str, Scale, bool]] = {
    "Gh": ("spatial", "one", False),
    "Gw": ("angular", "neg_inv_mc2", False),
    "Gv": ("linear", "inv_m", False),
    "Gh_iota": ("spatial", "one", True),
    "Go": ("angular", "neg_one", True),
    "Gm": ("linear", "one", True),
    "Gg": ("vertical", "inv_m", False),
    "Gg_iota": ("vertical", "one", True),
    "Gk": ("angular_all", "one", False),
    "Gl": ("linear_all", "one", False),
    "Gk_iota": ("angular_all", "one", True),
    "Gl_iota": ("linear_all", "one", True),
}

#: Every gain name of Table 5.1 (plus the vertical gains and the blocks of eq. 5.13).
GAIN_NAMES: tuple[str, ...] = tuple(_TABLE)

_AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class GainSpec:
    """One row of Table 5.1 with its selected directions.

    Attributes:
        name: the gain's name (``GAIN_NAMES``).
        rows: indices into the spatial gain rows ``[k_x k_y k_z l_x l_y l_z]`` (``I_G``).
        scale: the scaling factor ``k_G`` (``one``, ``neg_one``, ``inv_m``, ``neg_inv_mc2``).
        impulse: True when ``S_a = H̄aa`` (momentum gains, unit impulse input).
        label: the name with its direction suffix, e.g. ``"Go:xy"``.
    """

    name: str
    rows: tuple[int, ...]
    scale: Scale
    impulse: bool
    label: str


def parse_gain(gain: str, planar: bool) -> GainSpec:
    """The :class:`GainSpec` of a gain string like ``"Go"`` or ``"Go:xy"`` (Table 5.1)."""
    name, _, dirs = gain.partition(":")
    if name not in _TABLE:
        raise GainError(f'gain "{gain}" is unknown; known gains: {", ".join(GAIN_NAMES)}')
    kind, scale, impulse = _TABLE[name]
    if kind == "spatial":
        default, base, allowed = "xyz", None, ""
    elif kind in ("angular", "angular_all"):
        default, base, allowed = ("z" if planar else "xyz"), 0, ("z" if planar else "xyz")
    elif kind == "linear":
        default, base, allowed = ("x" if planar else "xy"), 3, ("x" if planar else "xy")
    elif kind == "linear_all":
        default, base, allowed = ("xy" if planar else "xyz"), 3, ("xy" if planar else "xyz")
    else:  # vertical
        default, base, allowed = ("y" if planar else "z"), 3, ("y" if planar else "z")
    if base is None:
        if dirs:
            raise GainError(f'gain "{gain}": the spatial gain takes no direction suffix')
        rows: tuple[int, ...] = tuple(range(6))
    else:
        dirs = dirs or default
        if any(d not in allowed for d in dirs) or len(set(dirs)) != len(dirs):
            raise GainError(
                f'gain "{gain}": directions must be distinct letters of "{allowed}" '
                f"for this {'2D' if planar else '3D'} mechanism"
            )
        rows = tuple(base + _AXES[d] for d in sorted(dirs))
    label = name if base is None or dirs == default else f"{name}:{''.join(sorted(dirs))}"
    return GainSpec(name=name, rows=rows, scale=scale, impulse=impulse, label=label)


@dataclass(frozen=True, eq=False)
class GeneralizedGain:
    """Generalized gain matrices ``G_a`` (eq. 5.18) for N poses.

    Attributes:
        spec: the gain.
        G: (N, n_G, na) gain matrices; ``inf`` at singular poses.
        singular: (N,) True where the gain is undefined (``|c| = 0`` for Gω).
    """

    spec: GainSpec
    G: FloatArray
    singular: NDArray[np.bool_]


def generalized_gain(
    hb: HBar,
    spec: GainSpec,
    spatial_velocity: FloatArray | None = None,
    spatial_impulse: FloatArray | None = None,
) -> GeneralizedGain:
    """``G_a = k_G I_G Gha(Δq̇a) S_a⁻¹`` (eq. 5.18, Table 5.1) for every pose of ``hb``.

    Args:
        hb: batched H-bar blocks.
        spec: the gain (see :func:`parse_gain`).
        spatial_velocity: optional precomputed ``Gha(Δq̇a)`` (N, 6, na) to share between gains.
        spatial_impulse: optional precomputed ``Gha(ιa) = Gha(Δq̇a) H̄aa⁻¹`` (5.14), so that
            every momentum gain is a row selection and scaling (no solve).
    """
    if spec.impulse and spatial_impulse is not None and spec.scale in ("one", "neg_one"):
        G = spatial_impulse[:, list(spec.rows), :]
        G = -G if spec.scale == "neg_one" else G.copy()
        return GeneralizedGain(spec=spec, G=G, singular=np.zeros(hb.n_poses, dtype=bool))
    Gh = spatial_gain_matrix(hb) if spatial_velocity is None else spatial_velocity
    G = Gh[:, list(spec.rows), :]
    singular = np.zeros(hb.n_poses, dtype=bool)
    if spec.scale == "neg_one":
        G = -G
    elif spec.scale == "inv_m":
        G = G / hb.mass
    elif spec.scale == "neg_inv_mc2":
        c2, singular = c_squared(hb.c)
        factor = np.where(singular, 0.0, -inv_or_inf(c2, singular) / hb.mass)
        G = G * factor[:, None, None]
    if spec.impulse:
        G = right_solve(np.where(np.isfinite(G), G, 0.0), hb.Haa)
    G = fill_singular(G, singular)
    return GeneralizedGain(spec=spec, G=G, singular=singular)
