"""Momentum QP: the equations of motion hold, the soles can carry every command, limits hold."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from balance_estimators.control.momentum_qp import (
    FrameTarget,
    MomentumQP,
    QpParameters,
    QpStatus,
    QpTargets,
    contact_basis,
)
from balance_estimators.gait.runner import _geometry
from sim_bridge.sim import resolve_model

G = 9.81
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@pytest.fixture(scope="module")
def qp_setup(robot):  # type: ignore[no-untyped-def]
    path = resolve_model("biped")
    feet = (robot.frame_id("left_foot"), robot.frame_id("right_foot"))
    corners = {
        feet[0]: _geometry(path, "left_foot").corners_local,
        feet[1]: _geometry(path, "right_foot").corners_local,
    }
    return feet, corners


def make_qp(robot, qp_setup, **overrides):  # type: ignore[no-untyped-def]
    _, corners = qp_setup
    return MomentumQP(robot, corners, QpParameters(**overrides))


def hold_targets(robot, q, support, moving=(), com_offset=(0.0, 0.0, 0.0)):  # type: ignore[no-untyped-def]
    data = robot.model.createData()
    com = np.asarray(pin.centerOfMass(robot.model, data, q), dtype=float)
    pin.framesForwardKinematics(robot.model, data, q)
    return QpTargets(
        com_position=com + np.asarray(com_offset, dtype=float),
        com_velocity=np.zeros(3),
        pelvis_rotation=data.oMf[robot.frame_id("pelvis")].rotation.copy(),
        support=tuple(support),
        moving=tuple(
            FrameTarget(f, data.oMf[f].translation.copy(), data.oMf[f].rotation.copy())
            for f in moving
        ),
        posture=np.asarray(q[7:], dtype=float).copy(),
        posture_velocity=np.zeros(robot.model.nv - 6),
    )


def eom_residual(robot, q, v, res):  # type: ignore[no-untyped-def]
    """|M q̈ + h − Sᵀτ − Σ J_cᵀ w_c| with the solution's own (unclipped, undamped) torques."""
    model, data = robot.model, robot.model.createData()
    M = pin.crba(model, data, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(model, data, q, v)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    rhs = M @ res.acceleration + h
    for fid, w in res.wrenches.items():
        rhs -= pin.getFrameJacobian(model, data, fid, LWA).T @ w
    return rhs  # base rows must be 0, joint rows = τ


def test_contact_basis_wrench_cop_inside_and_friction_pyramid():
    rng = np.random.default_rng(3)
    corners = np.array(
        [[-0.07, -0.05, 0.0], [0.11, -0.05, 0.0], [0.11, 0.05, 0.0], [-0.07, 0.05, 0.0]]
    )
    origin = np.array([0.02, 0.0, 0.05])
    Gm = contact_basis(corners, origin, 0.7)
    assert Gm.shape == (6, 16)
    # one generator: its moment is r × f about the origin
    u = Gm[:3, 0]
    assert np.allclose(Gm[3:, 0], np.cross(corners[0] - origin, u))
    for _ in range(200):
        w = Gm @ rng.uniform(0.0, 10.0, 16)
        f, m = w[:3], w[3:]
        assert abs(f[0]) <= 0.7 * f[2] + 1e-9 and abs(f[1]) <= 0.7 * f[2] + 1e-9
        # COP on z = 0: moment about the COP has no horizontal part
        dz = 0.0 - origin[2]
        x = origin[0] + (-m[1] + dz * f[0]) / f[2]
        y = origin[1] + (m[0] + dz * f[1]) / f[2]
        assert -0.07 - 1e-9 <= x <= 0.11 + 1e-9 and -0.05 - 1e-9 <= y <= 0.05 + 1e-9


@pytest.mark.parametrize("support", [(0, 1), (0,), (1,)])
def test_holding_still_is_static_equilibrium(robot, standing, qp_setup, support):
    """Targets at the current state: q̈ ≈ 0, the feet carry m g, (EoM) holds exactly."""
    feet, _ = qp_setup
    frames = [feet[k] for k in support]
    ctl = make_qp(robot, qp_setup, damping_compensation=False)
    v = np.zeros(robot.model.nv)
    tg = hold_targets(robot, standing, frames, moving=[f for f in feet if f not in frames])
    res = ctl.solve(standing, v, tg)
    assert not res.status & (QpStatus.NOT_CONVERGED | QpStatus.INVALID_INPUT)
    r = eom_residual(robot, standing, v, res)
    assert np.abs(r[:6]).max() < 1e-4  # N, N·m (ProxQP eps 1e-6 on the scaled rows)
    assert np.allclose(r[6:], res.torques, atol=1e-4)
    fz = sum(w[2] for w in res.wrenches.values())
    if len(frames) == 2:
        assert fz == pytest.approx(robot.mass * G, rel=1e-3)
        assert np.abs(res.acceleration).max() < 0.05
    else:
        # the COM is 7 cm beside the sole: the COP goes to the sole's inner edge and the
        # robot starts to tip (it cannot be held), without pulling on the floor
        assert 0.0 < fz <= robot.mass * G * 1.05
        ((fid, w),) = res.wrenches.items()
        cop = ctl.cop(fid, w)
        assert cop is not None
        ys = ctl.corners[fid][:, 1]  # the sole corners, pulled in by sole_margin
        inner = ys.min() if fid == feet[0] else ys.max()
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, standing)
        local = data.oMf[fid].rotation.T @ (cop - data.oMf[fid].translation)
        assert local[1] == pytest.approx(inner, abs=1e-3)


def test_momentum_rate_equals_the_contact_forces_minus_gravity(robot, standing, qp_setup):
    """Newton for the whole robot: A_G q̈ + Ȧ_G q̇ = Σ f − m g (linear part), any request."""
    feet, _ = qp_setup
    ctl = make_qp(robot, qp_setup)
    rng = np.random.default_rng(7)
    for _ in range(5):
        v = np.concatenate([rng.normal(0, 0.2, 6), rng.normal(0, 0.5, robot.model.nv - 6)])
        tg = hold_targets(robot, standing, feet, com_offset=rng.normal(0, 0.02, 3))
        res = ctl.solve(standing, v, tg)
        data = robot.model.createData()
        pin.computeCentroidalMapTimeVariation(robot.model, data, standing, v)
        hdot = data.Ag @ res.acceleration + data.dAg @ v
        f = sum(w[:3] for w in res.wrenches.values())
        assert np.allclose(hdot[:3], f - robot.mass * np.array([0, 0, G]), atol=1e-3)


def test_a_feasible_com_request_is_met(robot, standing, qp_setup):
    """1 cm forward COM error in double support: c̈ = k_p·0.01 m, ground force m c̈.

    Without the posture task (its reference here is the current posture, which a COM shift
    must leave; the gait's posture reference comes from the IK and moves with the COM) and
    with a negligible force regularization (the default 1e-4 costs 2 % of this request).
    """
    feet, _ = qp_setup
    ctl = make_qp(robot, qp_setup, posture_weight=0.0, force_regularization=1e-8)
    v = np.zeros(robot.model.nv)
    res = ctl.solve(standing, v, hold_targets(robot, standing, feet, com_offset=(0.01, 0, 0)))
    fx = sum(w[0] for w in res.wrenches.values())
    assert fx == pytest.approx(robot.mass * ctl.params.com_kp * 0.01, rel=0.02)


def test_an_infeasible_request_stays_inside_sole_friction_and_torque_limits(
    robot, standing, qp_setup
):
    """A 0.3 m COM error in single support asks for far more than one sole can carry."""
    feet, _ = qp_setup
    ctl = make_qp(robot, qp_setup)
    v = np.zeros(robot.model.nv)
    for off in ((0.3, 0, 0), (-0.3, 0, 0), (0, 0.3, 0), (0, -0.3, 0)):
        tg = hold_targets(robot, standing, [feet[0]], moving=[feet[1]], com_offset=off)
        res = ctl.solve(standing, v, tg)
        assert np.all(np.abs(res.torques) <= ctl.tau_max + 1e-9)
        w = res.wrenches[feet[0]]
        assert w[2] > 0
        mu = ctl.params.friction
        assert abs(w[0]) <= mu * w[2] + 1e-6 and abs(w[1]) <= mu * w[2] + 1e-6
        cop = ctl.cop(feet[0], w, height=0.0)
        assert cop is not None
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, standing)
        M = data.oMf[feet[0]]
        local = M.rotation.T @ (cop - M.translation)
        assert -0.07 - 1e-3 <= local[0] <= 0.11 + 1e-3 and -0.05 - 1e-3 <= local[1] <= 0.05 + 1e-3


def test_without_contact_the_robot_falls_freely(robot, standing, qp_setup):
    ctl = make_qp(robot, qp_setup)
    v = np.zeros(robot.model.nv)
    feet, _ = qp_setup
    res = ctl.solve(standing, v, hold_targets(robot, standing, [], moving=feet))
    assert res.wrenches == {}
    data = robot.model.createData()
    pin.computeCentroidalMapTimeVariation(robot.model, data, standing, v)
    hdot = data.Ag @ res.acceleration
    assert np.allclose(hdot[:3] / robot.mass, [0, 0, -G], atol=1e-4)


def test_servo_targets_follow_the_predicted_motion(robot, standing, qp_setup):
    feet, _ = qp_setup
    ctl = make_qp(robot, qp_setup, dt=0.005)
    rng = np.random.default_rng(1)
    v = np.concatenate([np.zeros(6), rng.normal(0, 0.5, robot.model.nv - 6)])
    res = ctl.solve(standing, v, hold_targets(robot, standing, feet))
    T = 0.005
    qdd = res.acceleration[6:]
    predicted = standing[7:] + v[6:] * T / 2 + qdd * T * T / 8
    assert np.allclose(res.positions, np.clip(predicted, ctl.lower, ctl.upper))
    assert np.all(res.positions >= ctl.lower) and np.all(res.positions <= ctl.upper)
    assert np.allclose(res.velocities, v[6:] + qdd * T / 2)


def test_bad_input_never_produces_nan(robot, standing, qp_setup):
    feet, _ = qp_setup
    ctl = make_qp(robot, qp_setup)
    v = np.zeros(robot.model.nv)
    v[8] = np.nan
    res = ctl.solve(standing, v, hold_targets(robot, standing, feet))
    assert res.status & QpStatus.INVALID_INPUT
    assert np.all(np.isfinite(res.torques)) and np.all(np.isfinite(res.positions))
    bad = hold_targets(robot, standing, feet, com_offset=(np.inf, 0, 0))
    assert ctl.solve(standing, np.zeros(robot.model.nv), bad).status & QpStatus.INVALID_INPUT


def test_parameters_reject_bad_values():
    from balance_estimators.errors import ConfigError

    with pytest.raises(ConfigError, match="com_kp"):
        QpParameters(com_kp=-1.0)
    with pytest.raises(ConfigError, match="unknown QP parameters"):
        QpParameters.from_mapping({"comkp": 1.0})


def test_tracking_yaml_holds_the_library_defaults():
    """config/tracking.yaml's qp section (the node's defaults) equals QpParameters()."""
    from pathlib import Path

    import yaml

    cfg = Path(__file__).resolve().parents[2] / "config" / "tracking.yaml"
    doc = yaml.safe_load(cfg.read_text(encoding="utf-8"))
    section = doc["/**/tracking_node"]["ros__parameters"]
    assert section["controller"] in ("ik", "qp")
    from_yaml = QpParameters.from_mapping(dict(section["qp"]))
    assert from_yaml == QpParameters()


@pytest.mark.parametrize("com_x", [1e150, 1e200, 1e300])
def test_an_absurd_target_does_not_poison_the_next_solves(robot, standing, qp_setup, com_x):
    """A finite but absurd COM target is refused as INVALID_INPUT (fallback command), and the
    normal targets after it are solved again: no NaN warm start carried to the next tick."""
    feet, _ = qp_setup
    ctl = make_qp(robot, qp_setup)
    v = np.zeros(robot.model.nv)
    normal = hold_targets(robot, standing, feet)
    before = ctl.solve(standing, v, normal)
    bad = ctl.solve(standing, v, hold_targets(robot, standing, feet, com_offset=(com_x, 0, 0)))
    assert bad.status & QpStatus.INVALID_INPUT
    assert np.all(np.isfinite(bad.torques)) and np.all(np.isfinite(bad.positions))
    for _ in range(3):
        res = ctl.solve(standing, v, normal)
        assert not res.status & (QpStatus.NOT_CONVERGED | QpStatus.INVALID_INPUT)
        assert np.all(np.isfinite(res.torques)) and np.all(np.isfinite(res.acceleration))
        assert np.allclose(res.torques, before.torques, atol=1e-6)


def test_a_nonfinite_solution_is_not_used_as_the_next_warm_start(robot, standing, qp_setup):
    """Whatever makes ProxQP return NaN (here: an absurd target that gets past the input
    check), the next solve starts cold and is finite again."""
    feet, _ = qp_setup
    ctl = make_qp(robot, qp_setup)
    v = np.zeros(robot.model.nv)
    normal = hold_targets(robot, standing, feet)
    before = ctl.solve(standing, v, normal)
    ctl.max_problem_magnitude = np.inf  # let the absurd problem through to the solver
    bad = ctl.solve(standing, v, hold_targets(robot, standing, feet, com_offset=(1e200, 0, 0)))
    assert bad.status & QpStatus.INVALID_INPUT
    assert np.all(np.isfinite(bad.torques)) and np.all(np.isfinite(bad.positions))
    res = ctl.solve(standing, v, normal)
    assert not res.status & (QpStatus.NOT_CONVERGED | QpStatus.INVALID_INPUT)
    assert np.allclose(res.torques, before.torques, atol=1e-6)
