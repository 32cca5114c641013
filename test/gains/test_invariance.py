"""Invariance of the angular gains to the passive contact angle (sections 5.4.1, 6.2.3)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from balance_estimators.gains.evaluate import evaluate
from balance_estimators.gains.families import get_family
from balance_estimators.gains.tree import rotation_about

_X = np.array([1.0, 0.0, 0.0])
_Y = np.array([0.0, 1.0, 0.0])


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


@pytest.mark.parametrize("target", [np.pi / 2 - 1e-4, np.pi / 2 - 1e-7, np.pi / 2, -np.pi / 2])
def test_spatial_gains_exact_through_the_euler_singularity(target: float) -> None:
    """Rotating the whole 3D biped about y until the contact's x-y-z Euler angles lock
    (qpy = ±π/2) rotates every vector gain by the same rotation and changes nothing else:
    the passive coordinates are the contact's angular velocity, not the Euler rates (which
    gave wrong gains near the lock and a LinAlgError at it)."""
    fam = get_family("biped5_3d")
    P = fam.key_poses("lhs", 4, seed=7)
    delta = target - P[:, 1]
    Q = P.copy()
    Q[:, [1, 3, 5]] += delta[:, None]  # qpy → target, every relative joint angle kept
    np.testing.assert_allclose(fam.joint_angles(Q)[:, 3:], fam.joint_angles(P)[:, 3:], atol=1e-15)
    for gain in ("Go:xyz", "Gw:xyz", "Gl_iota", "Gk_iota", "Gl"):
        a = evaluate(fam, None, P, gain).gains
        b = evaluate(fam, None, Q, gain).gains
        for i in range(P.shape[0]):
            # world rotation taking pose P[i] to Q[i]: Rx(qpx) Ry(δ) Rx(qpx)ᵀ
            Rx = rotation_about(_X, P[i : i + 1, 0])[0]
            R = Rx @ rotation_about(_Y, delta[i : i + 1])[0] @ Rx.T
            np.testing.assert_allclose(b[i], R @ a[i], rtol=0, atol=1e-9 * np.abs(a[i]).max())


def test_spherical_contact_needs_three_concurrent_passive_joints() -> None:
    """The angular-velocity passive coordinates are only offered for a spherical contact:
    a planar tree (one passive joint) marked spherical_contact raises GainError."""
    from dataclasses import replace

    from balance_estimators.errors import GainError

    fam = get_family("ip2")
    with pytest.raises(GainError, match="spherical_contact"):
        replace(fam.tree(fam.nominal), spherical_contact=True)
    tree = get_family("biped5_3d").tree(get_family("biped5_3d").nominal)
    assert tree.spherical_contact and tree.n_passive == 3
