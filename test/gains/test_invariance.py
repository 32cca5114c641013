"""Invariance of the angular gains to the passive contact angle (sections 5.4.1, 6.2.3)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from balance_estimators.gains.evaluate import evaluate
from balance_estimators.gains.families import get_family


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), tilt=st.floats(-0.6, 0.6))
def test_planar_angular_gains_invariant_to_contact_angle(seed: int, tilt: float) -> None:
    """2D: Gω and Go are independent of the passive contact angle q1 (section 5.4.1);
    the linear gains are not."""
    fam = get_family("biped5_2d")
    rng = np.random.default_rng(seed)
    x = fam.lower + rng.uniform(0, 1, fam.n_parameters) * (fam.upper - fam.lower)
    P = fam.key_poses("lhs", 4, seed=seed)
    Q = P.copy()
    Q[:, 0] += tilt
    for gain in ("Gw", "Go"):
        a = evaluate(fam, x, P, gain).per_pose
        b = evaluate(fam, x, Q, gain).per_pose
        np.testing.assert_allclose(a, b, rtol=1e-9)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), tx=st.floats(-0.4, 0.4), ty=st.floats(-0.4, 0.4))
def test_spatial_angular_gain_norms_invariant_to_contact_rotation(
    seed: int, tx: float, ty: float
) -> None:
    """3D: rotating the whole biped about its spherical contact rotates every gain vector,
    so the 2-norms of the full (xyz) angular gains and of Gh are unchanged."""
    fam = get_family("biped5_3d")
    rng = np.random.default_rng(seed)
    x = fam.lower + rng.uniform(0, 1, fam.n_parameters) * (fam.upper - fam.lower)
    P = fam.key_poses("lhs", 3, seed=seed)
    Q = P.copy()
    # tilt the contact only, keeping every relative joint angle (pose angles are absolute)
    Q[:, [0, 2, 4]] += tx
    Q[:, [1, 3, 5]] += ty
    assert np.allclose(fam.joint_angles(Q)[:, 3:], fam.joint_angles(P)[:, 3:])
    # angular gains (xyz) and the blocks Gl, Gk of the spatial momentum gain (5.13) rotate
    for gain in ("Gw:xyz", "Go:xyz", "Gl_iota", "Gk_iota"):
        a = evaluate(fam, x, P, gain).per_pose
        b = evaluate(fam, x, Q, gain).per_pose
        np.testing.assert_allclose(a, b, rtol=1e-9)
