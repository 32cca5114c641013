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


def _biped() -> PinocchioFamily:
    path = MODELS / "biped.xml"
    if not path.is_file():
        pytest.skip("biped.xml not committed")
    return PinocchioFamily.from_mjcf(path, "right_sole")


def test_non_unit_quaternion_pose_raises_naming_poses() -> None:
    """A configuration whose free-flyer quaternion is not unit (here a tilted base scaled by
    1.5, which gave different gains) raises GainError naming ``poses`` and the joint; a
    quaternion unit within 1e-6 is accepted and gives the unit quaternion's gains."""
    fam = _biped()
    P = fam.key_poses("lhs", 3, seed=1)
    q = pin.Quaternion(pin.rpy.rpyToMatrix(0.3, 0.2, 0.0))
    P[:, 3:7] = [q.x, q.y, q.z, q.w]
    ref = evaluate(fam, None, P, "Go:xy").per_pose
    for scale in (1.5, 0.5, 1 + 1e-5):
        Q = P.copy()
        Q[1, 3:7] *= scale
        with pytest.raises(GainError, match=r"^poses: pose 1 .*quaternion .*q\[3:7\]"):
            evaluate(fam, None, Q, "Go:xy")
    Q = P.copy()
    Q[:, 3:7] *= 1 + 1e-7
    np.testing.assert_allclose(evaluate(fam, None, Q, "Go:xy").per_pose, ref, rtol=1e-5)


def test_mass_scales_must_be_positive() -> None:
    """A zero or negative mass scale (was Pinocchio's RuntimeError "The 3d inertia should
    be positive") and bounds or mass_bounds allowing one raise GainError naming them."""
    from balance_estimators.gains.optimizer import SerialExecutor, optimize

    fam = _biped()
    for value in (-1.0, 0.0):
        x = np.ones(fam.n_parameters)
        x[3] = value
        name = fam.parameter_names[3]
        with pytest.raises(GainError, match=rf"^parameters: {name} = .*expected {name} > 0"):
            evaluate(fam, x, None, "Go:xy")
    bounds = np.column_stack([fam.lower, fam.upper])
    bounds[2, 0] = -0.5
    with pytest.raises(GainError, match=rf"^bounds: min of {fam.parameter_names[2]}"):
        optimize(fam, bounds, executor=SerialExecutor())
    with pytest.raises(GainError, match="mass_bounds"):
        PinocchioFamily(fam.model, "right_sole", mass_bounds=(0.0, 2.0))


def test_malformed_mjcf_is_a_model_error(tmp_path: Path) -> None:
    """A file that is not MJCF raises ModelError naming ``model`` (was the parser's
    RuntimeError)."""
    bad = tmp_path / "robot.xml"
    bad.write_text("# not a robot\n")
    with pytest.raises(ModelError, match=r"^model: Pinocchio could not load .*robot\.xml"):
        PinocchioFamily.from_mjcf(bad, "right_sole")


BALL_LEG = """<mujoco><worldbody>
<body name="base" pos="0 0 1"><freejoint/><geom type="box" size=".1 .1 .1" mass="5"/>
 <body name="leg" pos="0 0 -0.2"><joint name="hip" type="ball"/>
  <geom type="capsule" fromto="0 0 0 0 0 -0.5" size=".03" mass="2"/>
  <body name="shin" pos="0 0 -0.5"><joint name="knee" type="hinge" axis="0 1 0" limited="false"/>
   <geom type="capsule" fromto="0 0 0 0 0 -0.4" size=".03" mass="1"/>
   <site name="sole" pos="0 0 -0.4"/></body></body></body></worldbody></mujoco>"""


def test_lhs_key_poses_of_a_ball_joint_are_valid_poses(tmp_path: Path) -> None:
    """A ball joint's quaternion is sampled component by component: key_poses normalises it
    (and any unbounded revolute's (cos, sin)), so its own poses pass check_poses."""
    path = tmp_path / "ball_leg.xml"
    path.write_text(BALL_LEG)
    fam = PinocchioFamily.from_mjcf(path, "sole")
    P = fam.key_poses("lhs", 16, seed=3)
    checked = fam.check_poses(P)
    for _, start, size in fam._unit_blocks:
        np.testing.assert_allclose(np.linalg.norm(checked[:, start : start + size], axis=1), 1.0)
    assert np.ptp(P[:, 7:11], axis=0).min() > 0.1  # still spread, not collapsed to one pose
    res = evaluate(fam, None, P, "Go")
    assert np.isfinite(res.objective)
