"""The generic free-flyer family: contact-rooted gains of any Pinocchio robot model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from balance_estimators.errors import GainError, ModelError
from balance_estimators.gains.evaluate import evaluate
from balance_estimators.gains.families import get_family
from balance_estimators.gains.generalized import GAIN_NAMES
from balance_estimators.gains.mechanism import build_mechanism
from balance_estimators.gains.pinocchio_family import PinocchioFamily

MODELS = Path(__file__).resolve().parents[2] / "sim_bridge" / "models"


def test_free_flyer_model_reproduces_spherical_contact_gains() -> None:
    """The 3D 5-link biped as a free-flyer model standing on its foot gives the same gains
    as the contact-rooted (spherical joint) model, for every gain of Table 5.1."""
    fam = get_family("biped5_3d")
    x = fam.nominal
    mech = build_mechanism(fam.tree(x), virtual=False, free_flyer=True)
    generic = PinocchioFamily(mech.model, "contact", "biped5_3d_ff")
    poses = fam.key_poses("lhs", 5, seed=2)
    qs = np.array([mech.configuration(a) for a in fam.joint_angles(poses)])
    for gain in GAIN_NAMES:
        a = evaluate(fam, x, poses, gain).gains
        b = evaluate(generic, None, qs, gain).gains
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("robot", ["biped.xml", "humanoid.xml"])
def test_project_robot_gains_on_either_foot(robot: str) -> None:
    """The project robots: finite gains at the neutral pose and 16 random poses on either
    sole; the angular momentum about the sole is unchanged by any actuator impulse."""
    path = MODELS / robot
    if not path.is_file():
        pytest.skip(f"{robot} not committed")
    for foot in ("left_sole", "right_sole"):
        fam = PinocchioFamily.from_mjcf(path, foot)
        res = evaluate(fam, None, None, "Go:xy")
        assert np.all(np.isfinite(res.gains)) and res.objective > 0
        assert res.gains.shape == (1, 2, fam.model.nv - 6)
        P = fam.key_poses("lhs", 16, seed=1)
        assert np.all(np.isfinite(evaluate(fam, None, P, "Gh_iota").gains))
        _check_impulse_response(fam, P[0])


def _check_impulse_response(fam: PinocchioFamily, q: np.ndarray) -> None:
    """Independent check of the contact-rooted reduction: solve the floating-base impulse
    problem with the sole point fixed (KKT: H Δv − Jcᵀ λ = [0; ι], Jc Δv = 0) and compare
    the linear momentum change with Gl(ι) ι (5.12) and Δk about the sole with 0 (5.10)."""
    model = fam.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    H = np.array(pin.crba(model, data, q))
    H = np.triu(H) + np.triu(H, 1).T
    Jc = pin.getFrameJacobian(model, data, fam.frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
    nv = model.nv
    iota = np.random.default_rng(0).normal(size=nv - 6)
    K = np.block([[H, -Jc.T], [Jc, np.zeros((3, 3))]])
    dv = np.linalg.solve(K, np.concatenate([np.zeros(6), iota, np.zeros(3)]))[:nv]
    h = pin.computeCentroidalMap(model, data, q) @ dv  # [l; k_C]
    c = data.com[0] - data.oMf[fam.frame_id].translation
    Gl = evaluate(fam, None, q[None, :], "Gl_iota").gains[0]
    np.testing.assert_allclose(h[:3], Gl @ iota, atol=1e-8)
    np.testing.assert_allclose(h[3:] + np.cross(c, h[:3]), 0.0, atol=1e-8)


def test_bad_contact_frame_and_model_raise() -> None:
    """Unknown frames and models without a free flyer raise named errors."""
    fam = get_family("biped5_3d")
    mech = build_mechanism(fam.tree(fam.nominal), virtual=False, free_flyer=True)
    with pytest.raises(GainError, match="contact_frame"):
        PinocchioFamily(mech.model, "nowhere")
    fixed = build_mechanism(fam.tree(fam.nominal), virtual=False).model
    with pytest.raises(ModelError, match="free flyer"):
        PinocchioFamily(fixed, "contact")
    assert isinstance(pin.neutral(mech.model), np.ndarray)
