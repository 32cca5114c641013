"""Velocity (2.14/5.4), momentum (5.8–5.9) and Featherstone's 2-link ratios (2.15–2.17)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from balance_estimators.gains.families import IP2, Family
from balance_estimators.gains.mechanism import full_crba
from balance_estimators.gains.momentum import momentum_gains
from balance_estimators.gains.velocity import velocity_gains

_ip2 = IP2()


@settings(max_examples=40, deadline=None)
@given(
    m1=st.floats(0.1, 0.9),
    c1=st.floats(0.1, 1.0),
    l1=st.floats(0.1, 1.0),
    l2=st.floats(0.1, 1.0),
    q1=st.floats(-0.8, 0.8),
    q2=st.floats(-1.5, 1.5),
)
def test_two_link_featherstone_ratio(
    m1: float, c1: float, l1: float, l2: float, q1: float, q2: float
) -> None:
    """2-link IP: Δq̇2/ι2 = H11/det(H); Gm = m Gv Δq̇2/ι2 (2.16); Go = m c² Gω Δq̇2/ι2 (2.17)."""
    x = np.array([m1, c1, l1, l2])
    pose = np.array([[q1, q2]])
    mech = _ip2.mechanism(x, virtual=False)
    H = full_crba(mech.model, mech.model.createData(), np.array([q1, q2]))
    ratio = H[0, 0] / np.linalg.det(H)
    dq = np.linalg.solve(H, np.array([0.0, 1.0]))  # response to a unit impulse ι2 = 1
    assert np.isclose(dq[1], ratio, rtol=1e-10)
    hb = _ip2.hbar(x, pose)
    assert np.isclose(1.0 / hb.Haa[0, 0, 0], ratio, rtol=1e-10)
    vg, mg = velocity_gains(hb), momentum_gains(hb)
    m, c2 = hb.mass, float(hb.c[0] @ hb.c[0])
    assert np.isclose(mg.Gm[0, 0, 0], m * vg.Gv[0, 0, 0] * ratio, rtol=1e-9, atol=1e-12)
    assert np.isclose(mg.Go[0, 0, 0], m * c2 * vg.Gw[0, 0, 0] * ratio, rtol=1e-9, atol=1e-12)
    # Gv is the COM velocity per unit Δq̇2 with the passive joint responding (2.15)
    data = mech.model.createData()
    dq_v = np.array([-H[0, 1] / H[0, 0], 1.0])
    Jc = pin.jacobianCenterOfMass(mech.model, data, np.array([q1, q2]))
    assert np.isclose(vg.Gv[0, 0, 0], (Jc @ dq_v)[0], rtol=1e-9, atol=1e-12)


Design = Callable[[Family, np.random.Generator], np.ndarray]


def test_velocity_gains_match_direct_com_motion(family: Family, random_design: Design) -> None:
    """Gva Δq̇a = Δv_C horizontal and Gωa Δq̇a = c × Δv_C / |c|² (2.11) from the COM Jacobian."""
    rng = np.random.default_rng(7)
    x = random_design(family, rng)
    pose = family.key_poses("lhs", 1, seed=8)
    mech = family.mechanism(x, virtual=False)
    q = mech.configuration(family.joint_angles(pose)[0])
    data = mech.model.createData()
    H = full_crba(mech.model, data, q)
    p = mech.n_passive_v
    dqa = rng.normal(size=mech.na)
    dq = np.concatenate([-np.linalg.solve(H[:p, :p], H[:p, p:] @ dqa), dqa])
    dv = pin.jacobianCenterOfMass(mech.model, data, q) @ dq
    c = pin.centerOfMass(mech.model, data, q)
    vg = velocity_gains(family.hbar(x, pose))
    w = np.cross(c, dv) / (c @ c)
    if family.planar:
        np.testing.assert_allclose(vg.Gv[0] @ dqa, dv[:1], atol=1e-10)
        np.testing.assert_allclose(vg.Gw[0] @ dqa, w[2:], atol=1e-10)
    else:
        np.testing.assert_allclose(vg.Gv[0] @ dqa, dv[:2], atol=1e-10)
        np.testing.assert_allclose(vg.Gw[0] @ dqa, w, atol=1e-10)


def test_momentum_gains_match_impulse_response(family: Family, random_design: Design) -> None:
    """Gma ιa = Δl (horizontal) and Goa ιa = c × Δl for an actuator impulse (5.5, 5.7)."""
    rng = np.random.default_rng(9)
    x = random_design(family, rng)
    pose = family.key_poses("lhs", 1, seed=10)
    mech = family.mechanism(x, virtual=False)
    q = mech.configuration(family.joint_angles(pose)[0])
    data = mech.model.createData()
    H = full_crba(mech.model, data, q)
    p = mech.n_passive_v
    iota = rng.normal(size=mech.na)
    dq = np.linalg.solve(H, np.concatenate([np.zeros(p), iota]))  # passive joint: no impulse
    dl = pin.jacobianCenterOfMass(mech.model, data, q) @ dq * family.hbar(x, pose).mass
    c = pin.centerOfMass(mech.model, data, q)
    mg = momentum_gains(family.hbar(x, pose))
    if family.planar:
        np.testing.assert_allclose(mg.Gm[0] @ iota, dl[:1], atol=1e-9)
        np.testing.assert_allclose(mg.Go[0] @ iota, np.cross(c, dl)[2:], atol=1e-9)
    else:
        np.testing.assert_allclose(mg.Gm[0] @ iota, dl[:2], atol=1e-9)
        np.testing.assert_allclose(mg.Go[0] @ iota, np.cross(c, dl), atol=1e-9)


def test_total_angular_momentum_about_contact_unchanged(
    family: Family, random_design: Design
) -> None:
    """Δk0 = 0: an actuator impulse leaves the angular momentum about the contact (5.10)."""
    rng = np.random.default_rng(11)
    x = random_design(family, rng)
    pose = family.key_poses("lhs", 1, seed=12)
    mech = family.mechanism(x, virtual=False)
    q = mech.configuration(family.joint_angles(pose)[0])
    data = mech.model.createData()
    H = full_crba(mech.model, data, q)
    p = mech.n_passive_v
    dq = np.linalg.solve(H, np.concatenate([np.zeros(p), rng.normal(size=mech.na)]))
    Ag = pin.ccrba(mech.model, data, q, dq)
    h = Ag @ dq  # [l; kC]
    c = pin.centerOfMass(mech.model, data, q)
    k0 = h[3:] + np.cross(c, h[:3])
    np.testing.assert_allclose(k0, 0.0, atol=1e-10)
