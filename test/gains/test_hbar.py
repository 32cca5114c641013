"""H-bar blocks (eq. 5.1): augmented inertia (2.12), spatial (5.14) and CMM (5.15) agree."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from balance_estimators.gains.centroidal import actuated_centroidal_momentum_matrix
from balance_estimators.gains.families import Family
from balance_estimators.gains.hbar import hbar_block
from balance_estimators.gains.mechanism import augmented_inertia_hbar, full_crba
from balance_estimators.gains.spatial import spatial_gain_matrix, spatial_gains

Design = Callable[[Family, np.random.Generator], np.ndarray]


def test_batched_hbar_matches_pinocchio_augmented_inertia(
    family: Family, random_design: Design
) -> None:
    """The vectorised H̄0a, H̄aa, c equal pin.crba on the model with virtual joints 0."""
    rng = np.random.default_rng(1)
    x = random_design(family, rng)
    poses = family.key_poses("lhs", 6, seed=3)
    hb = family.hbar(x, poses)
    mech = family.mechanism(x, virtual=True)
    angles = family.joint_angles(poses)
    for i in range(poses.shape[0]):
        ref = augmented_inertia_hbar(mech, angles[i])
        np.testing.assert_allclose(hb.H0a[i], ref.H0a[0], rtol=0, atol=1e-10)
        np.testing.assert_allclose(hb.Haa[i], ref.Haa[0], rtol=0, atol=1e-10)
        np.testing.assert_allclose(hb.c[i], ref.c[0], rtol=0, atol=1e-12)
        assert abs(ref.mass - hb.mass) < 1e-12


def test_spatial_gain_equals_actuated_centroidal_momentum_matrix(
    family: Family, random_design: Design
) -> None:
    """Gha(Δq̇a) from the augmented inertia H̄0a (5.14) equals CĀa from pin.ccrba (5.16)."""
    rng = np.random.default_rng(2)
    x = random_design(family, rng)
    poses = family.key_poses("lhs", 6, seed=4)
    mech_v = family.mechanism(x, virtual=True)
    mech_0 = family.mechanism(x, virtual=False)
    angles = family.joint_angles(poses)
    batched = spatial_gains(family.hbar(x, poses)).velocity
    for i in range(poses.shape[0]):
        Gh = spatial_gain_matrix(augmented_inertia_hbar(mech_v, angles[i]))[0]
        cmm = actuated_centroidal_momentum_matrix(mech_0, angles[i])
        np.testing.assert_allclose(Gh, cmm, rtol=0, atol=1e-10)
        np.testing.assert_allclose(batched[i], cmm, rtol=0, atol=1e-10)


def test_impulse_response_reproduces_hbar(family: Family, random_design: Design) -> None:
    """Solving H'Δq̇' = [ι0; 0; ιa] (2.12) gives ι0 = H̄0a Δq̇a and ιa = H̄aa Δq̇a."""
    rng = np.random.default_rng(5)
    x = random_design(family, rng)
    pose = family.key_poses("lhs", 1, seed=6)
    mech = family.mechanism(x, virtual=True)
    q = mech.configuration(family.joint_angles(pose)[0])
    Hp = full_crba(mech.model, mech.model.createData(), q)
    p = mech.n_passive_v
    dqa = rng.normal(size=mech.na)
    # the passive rows balance: Hpp Δq̇p + Hpa Δq̇a = 0
    dqp = -np.linalg.solve(Hp[3 : 3 + p, 3 : 3 + p], Hp[3 : 3 + p, 3 + p :] @ dqa)
    dq = np.concatenate([np.zeros(3), dqp, dqa])
    iota = Hp @ dq
    hb = family.hbar(x, pose)
    np.testing.assert_allclose(iota[3 : 3 + p], 0.0, atol=1e-10)
    np.testing.assert_allclose(iota[:3], hb.H0a[0] @ dqa, atol=1e-10)
    np.testing.assert_allclose(iota[3 + p :], hb.Haa[0] @ dqa, atol=1e-10)


def test_hbar_block_matches_definition() -> None:
    """hbar_block is Hβα − Hβp Hpp⁻¹ Hpα (5.1) on a random SPD matrix."""
    rng = np.random.default_rng(0)
    A = rng.normal(size=(6, 6))
    H = A @ A.T + 6 * np.eye(6)
    p, a = [0, 1], [2, 3, 4, 5]
    ref = H[np.ix_(a, a)] - H[np.ix_(a, p)] @ np.linalg.inv(H[np.ix_(p, p)]) @ H[np.ix_(p, a)]
    np.testing.assert_allclose(hbar_block(H, a, a, p), ref, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(ref) > 0)  # H̄aa is positive definite (section 5.1)
