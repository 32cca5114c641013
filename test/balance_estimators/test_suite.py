"""The estimator suite on the bundled robots: invariances, mirror symmetry, robustness, batch."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from balance_estimators.robot import Robot, mujoco_to_pinocchio
from balance_estimators.status import Status
from balance_estimators.suite import (
    ESTIMATORS,
    BalanceEstimateResult,
    BalanceEstimator,
    EstimatorConfig,
    estimator_from_yaml,
)

ROOT = Path(__file__).resolve().parents[2]


def _standing_states(
    robot: Robot, n: int, seed: int, scale: float = 0.6
) -> list[tuple[np.ndarray, np.ndarray]]:
    """The 'standing' keyframe with random velocities (m/s, rad/s of order ``scale``)."""
    mj = mujoco.MjModel.from_xml_path(str(robot.source))
    md = mujoco.MjData(mj)
    mujoco.mj_resetDataKeyframe(mj, md, 0)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        qvel = rng.normal(scale=scale, size=mj.nv)
        s = mujoco_to_pinocchio(robot, md.qpos, qvel)
        out.append((s.q, s.v))
    return out


def _points(r: BalanceEstimateResult) -> np.ndarray:
    return np.array([p.point for p in r.points])


def _statuses(r: BalanceEstimateResult) -> list[Status]:
    return [p.status for p in r.points]


@pytest.fixture(scope="module")
def biped_suite(biped: Robot) -> BalanceEstimator:
    """The suite with default parameters on the bundled biped."""
    return BalanceEstimator(biped)


@pytest.mark.parametrize("name", ["biped", "humanoid"])
def test_translation_and_yaw_move_every_point_rigidly(
    name: str, request: pytest.FixtureRequest
) -> None:
    """Translating the robot horizontally by d or yawing it by ψ about the world z axis maps
    every balance point (and the anchor) by the same rigid motion (flat ground, base-yawed FPE
    plane)."""
    suite = BalanceEstimator(request.getfixturevalue(name))
    d = np.array([0.7, -0.4, 0.0])
    psi = 0.9
    Rz = pin.utils.rpyToMatrix(0.0, 0.0, psi)
    for q, v in _standing_states(suite.robot, 10, 0):
        ref = suite.estimate(q, v, (True, True))
        qt = q.copy()
        qt[0:3] += d
        moved = suite.estimate(qt, v, (True, True))
        np.testing.assert_allclose(_points(moved), _points(ref) + d, atol=1e-9)
        assert _statuses(moved) == _statuses(ref)
        qy = q.copy()
        qy[0:3] = Rz @ q[0:3]
        quat = pin.Quaternion(Rz) * pin.Quaternion(q[6], q[3], q[4], q[5])
        qy[3:7] = [quat.x, quat.y, quat.z, quat.w]
        yawed = suite.estimate(qy, v, (True, True))
        np.testing.assert_allclose(_points(yawed), _points(ref) @ Rz.T, atol=1e-9)
        np.testing.assert_allclose(yawed.anchor, Rz @ ref.anchor, atol=1e-9)


def _mirror(robot: Robot, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mirror a state about the world x–z plane: y → −y, left ↔ right, roll/yaw angles negated
    (joints named after their x/z axes; a joint without a side, e.g. waist_roll, is its own
    mirror image)."""
    S = np.diag([1.0, -1.0, 1.0])
    qm, vm = q.copy(), v.copy()
    qm[0:3] = S @ q[0:3]
    qm[3:7] = [-q[3], q[4], -q[5], q[6]]
    vm[0:3] = S @ v[0:3]
    vm[3:6] = -S @ v[3:6]
    for j in robot.joints:
        side, other = ("left", "right") if j.name.startswith("left") else ("right", "left")
        o = robot.joint(other + j.name[len(side) :]) if j.name.startswith(side) else j
        sign = -1.0 if ("roll" in j.name or "yaw" in j.name) else 1.0
        qm[o.idx_q] = sign * q[j.idx_q]
        vm[o.idx_v] = sign * v[j.idx_v]
    return qm, vm


@pytest.mark.parametrize("name", ["biped", "humanoid"])
@pytest.mark.parametrize("contacts", [(True, True), (True, False)])
def test_mirrored_state_gives_mirrored_points(
    name: str, contacts: tuple[bool, bool], request: pytest.FixtureRequest
) -> None:
    """Both bundled robots are left/right symmetric: the mirrored state (contacts swapped)
    yields the mirrored COM, momentum and all six balance points, with the same statuses."""
    suite = BalanceEstimator(request.getfixturevalue(name))
    S = np.diag([1.0, -1.0, 1.0])
    for q, v in _standing_states(suite.robot, 8, 1):
        ref = suite.estimate(q, v, contacts)
        qm, vm = _mirror(suite.robot, q, v)
        mir = suite.estimate(qm, vm, contacts[::-1])
        np.testing.assert_allclose(mir.com, S @ ref.com, atol=1e-12)
        np.testing.assert_allclose(mir.angular_momentum, -S @ ref.angular_momentum, atol=1e-10)
        np.testing.assert_allclose(_points(mir), _points(ref) @ S, atol=1e-9)
        assert _statuses(mir) == _statuses(ref)


def _random_state(robot: Robot, data: st.DataObject) -> tuple[np.ndarray, np.ndarray]:
    nq, nv = robot.model.nq, robot.model.nv
    floats = st.floats(-1.0, 1.0, allow_nan=False)
    q = np.array(data.draw(st.lists(floats, min_size=nq, max_size=nq)))
    q[2] = data.draw(st.floats(-0.2, 1.5))
    quat = q[3:7] + np.array([0, 0, 0, 1.5])
    q[3:7] = quat / np.linalg.norm(quat)
    scale = data.draw(st.sampled_from([0.0, 1e-6, 0.3, 3.0, 30.0]))
    v = scale * np.array(data.draw(st.lists(floats, min_size=nv, max_size=nv)))
    return q, v


@pytest.mark.parametrize("name", ["biped", "humanoid"])
@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_random_states_give_finite_points_or_a_status(
    name: str, request: pytest.FixtureRequest, data: st.DataObject
) -> None:
    """Any state (random pose, speeds from 0 to 30, any contacts, with or without COP) gives
    finite numbers and a Status for every point; never an exception."""
    robot = request.getfixturevalue(name)
    suite = BalanceEstimator(robot)
    q, v = _random_state(robot, data)
    contacts = (data.draw(st.booleans()), data.draw(st.booleans()))
    cop = None if data.draw(st.booleans()) else np.array([q[0], q[1], 0.0])
    r = suite.estimate(q, v, contacts, cop)
    for p in r.points:
        assert np.isfinite(p.point).all() and isinstance(p.status, Status)
    for x in (r.com, r.cog, r.anchor, r.cop, r.sfpe_energy, r.sfpe_threshold, r.sfpe_alpha):
        assert np.isfinite(x).all()
    if not any(contacts):
        assert r.sfpe.status == Status.NO_CONTACT


def test_invalid_input_is_a_status(biped_suite: BalanceEstimator) -> None:
    """NaN in q, a wrong size, an infinite or malformed COP → every point INVALID_INPUT."""
    q, v = _standing_states(biped_suite.robot, 1, 2)[0]
    bad = q.copy()
    bad[9] = math.nan
    for r in (
        biped_suite.estimate(bad, v),
        biped_suite.estimate(q[:-1], v),
        biped_suite.estimate(q, v, cop=[0.0, math.inf, 0.0]),
        biped_suite.estimate(q, v, cop=1.0),
    ):
        assert all(p.status == Status.INVALID_INPUT for p in r.points)
        assert np.isfinite(_points(r)).all()


def test_disabled_estimators_report_disabled(biped: Robot) -> None:
    """Estimators not enabled by configuration report Status.DISABLED."""
    suite = BalanceEstimator(biped, EstimatorConfig(enabled=frozenset({"icp", "sfpe"})))
    q, v = _standing_states(biped, 1, 3)[0]
    r = suite.estimate(q, v)
    assert r.dcm.status == r.fpe.status == r.fpe3d.status == r.gfpe.status == Status.DISABLED
    assert r.icp.status != Status.DISABLED and r.sfpe.status != Status.DISABLED


@pytest.mark.parametrize("swing_leg", ["moving", "locked", "lateral"])
def test_batch_equals_per_state(biped: Robot, swing_leg: str) -> None:
    """estimate_batch returns, row by row, what estimate returns, with every swing-leg
    model (locked, lateral: including the whole robot's COM velocity and angular momentum)."""
    suite = BalanceEstimator(biped, EstimatorConfig(swing_leg=swing_leg))  # type: ignore[arg-type]
    states = _standing_states(biped, 12, 4)
    Q = np.array([s[0] for s in states])
    V = np.array([s[1] for s in states])
    C = np.array([[True, True], [True, False], [False, True], [False, False]] * 3)
    b = suite.estimate_batch(Q, V, C, workers=1)
    for i, (q, v) in enumerate(states):
        r = suite.estimate(q, v, tuple(C[i]))
        np.testing.assert_allclose(b.points[i], _points(r), atol=1e-12)
        assert list(b.status[i]) == [int(s) for s in _statuses(r)]
        assert b.sfpe_alpha[i] == pytest.approx(r.sfpe_alpha)
        np.testing.assert_allclose(b.com_velocity[i], r.com_velocity, atol=1e-12)
        np.testing.assert_allclose(b.angular_momentum[i], r.angular_momentum, atol=1e-12)


def test_batch_rejects_invalid_rows_as_estimate_does(biped_suite: BalanceEstimator) -> None:
    """A NaN row and a row with a velocity so large its squared norm overflows (1e200):
    INVALID_INPUT for every point with zero points, anchor and energies, as estimate() gives
    (the batch took 1e200 as a valid state and left garbage in the invalid rows' extras)."""
    states = _standing_states(biped_suite.robot, 3, 6)
    Q = np.array([s[0] for s in states])
    V = np.array([s[1] for s in states])
    Q[1, 0] = math.nan
    V[2, 0] = 1e200
    b = biped_suite.estimate_batch(Q, V, workers=1)
    for i in (1, 2):
        r = biped_suite.estimate(Q[i], V[i])
        assert set(_statuses(r)) == {Status.INVALID_INPUT}
        assert list(b.status[i]) == [int(Status.INVALID_INPUT)] * len(ESTIMATORS)
        assert not b.valid[i].any() and not b.points[i].any() and not b.anchor[i].any()
        assert b.sfpe_energy[i] == b.sfpe_threshold[i] == b.sfpe_alpha[i] == 0.0
    assert b.status[0].tolist() == [int(s) for s in _statuses(biped_suite.estimate(Q[0], V[0]))]


def test_threaded_batch_equals_serial_batch(biped_suite: BalanceEstimator) -> None:
    """Splitting the rows over 2 threads returns exactly the serial result."""
    states = _standing_states(biped_suite.robot, 40, 5)
    Q = np.array([s[0] for s in states])
    V = np.array([s[1] for s in states])
    serial = biped_suite.estimate_batch(Q, V, workers=1)
    threaded = biped_suite.estimate_batch(Q, V, workers=2)
    np.testing.assert_array_equal(serial.points, threaded.points)
    np.testing.assert_array_equal(serial.status, threaded.status)


_BUILDS_PROBE = """
import json, numpy as np, numba.np.ufunc.parallel as pool
from balance_estimators import suite
from balance_estimators.robot import load_robot
est = suite.BalanceEstimator(load_robot({model!r}))
n = est.robot.neutral()
Q, V = np.tile(n.q, (8, 1)), np.tile(n.v, (8, 1))
out = {{}}
est.estimate_batch(Q, V, workers=1)
out["pool_after_serial"] = bool(pool._is_initialized)
est.estimate_batch(Q, V, workers=2)
out["pool_after_parallel"] = bool(pool._is_initialized)
out["hits"] = [sum(k.stats.cache_hits.values()) for k in
               (suite._batch_core_serial, suite._batch_core_parallel)]
print(json.dumps(out))
"""


def test_serial_and_parallel_builds_keep_separate_caches(
    biped_suite: BalanceEstimator, biped: Robot
) -> None:
    """One body, two builds: loaded from the on-disk cache in a fresh process, the serial
    build does not start numba's thread pool and the parallel one does (a shared cache entry
    would hand one build's code to the other)."""
    import json
    import subprocess
    import sys

    n = biped.neutral()
    biped_suite.estimate_batch(n.q[None, :], n.v[None, :], workers=1)  # both builds cached
    biped_suite.estimate_batch(np.tile(n.q, (4, 1)), np.tile(n.v, (4, 1)), workers=2)
    code = _BUILDS_PROBE.format(model=str(biped.source))
    run = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True
    )
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["hits"] == [1, 1], out  # both came from the cache, not compiled here
    assert out["pool_after_serial"] is False and out["pool_after_parallel"] is True


def test_config_file_builds_the_suite() -> None:
    """config/estimator.yaml is a valid ROS 2 parameter file for every estimator."""
    suite = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    assert suite.config.enabled == frozenset(ESTIMATORS)
    assert suite.robot.model.nv == 20


def _is_leg_joint(name: str, leg: str) -> bool:
    """A joint of the bundled robots' `leg` ("left"/"right"): hip, knee or ankle."""
    return name.startswith(f"{leg}_") and any(k in name for k in ("hip", "knee", "ankle"))


def _leg_velocity_state(
    robot: Robot, leg: str, seed: int, body: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """The standing keyframe, random joint velocities of one leg (rad/s) and, with `body`
    > 0, random velocities of the rest (free flyer and other joints) of that scale."""
    q, v = _standing_states(robot, 1, seed, scale=max(body, 1e-9))[0]
    v = v if body > 0.0 else np.zeros(robot.model.nv)
    rng = np.random.default_rng(seed + 1)
    for j in robot.joints:
        if _is_leg_joint(j.name, leg):
            v[j.idx_v] = rng.normal(scale=2.0)
    return q, v


def _without_leg(robot: Robot, v: np.ndarray, leg: str) -> np.ndarray:
    out = v.copy()
    for j in robot.joints:
        if _is_leg_joint(j.name, leg):
            out[j.idx_v] = 0.0
    return out


@pytest.mark.parametrize("name", ["biped", "humanoid"])
def test_a_locked_swing_leg_is_carried_by_the_body(name: str) -> None:
    """swing_leg "locked": the lifted leg's joint velocities change no point (the points
    are those of the robot with that leg held still), while the reported COM velocity and
    angular momentum stay the whole robot's (those of the "moving" suite, which sees the
    leg and whose points do move)."""
    from balance_estimators.robot import load_robot

    robot = load_robot(ROOT / "sim_bridge" / "models" / f"{name}.xml")
    locked = BalanceEstimator(robot, EstimatorConfig(swing_leg="locked"))
    moving = BalanceEstimator(robot, EstimatorConfig(swing_leg="moving"))
    for leg, contacts in (("left", (False, True)), ("right", (True, False))):
        for seed in (7, 11):
            q, v = _leg_velocity_state(robot, leg, seed, body=0.3)
            held = moving.estimate(q, _without_leg(robot, v, leg), contacts)
            seen = locked.estimate(q, v, contacts)
            whole = moving.estimate(q, v, contacts)
            np.testing.assert_allclose(_points(seen), _points(held), atol=1e-9)
            assert _statuses(seen) == _statuses(held)
            assert np.abs(_points(whole) - _points(held)).max() > 0.01  # the leg's motion
            np.testing.assert_allclose(seen.com_velocity, whole.com_velocity, atol=1e-12)
            np.testing.assert_allclose(seen.angular_momentum, whole.angular_momentum, atol=1e-12)
            np.testing.assert_allclose(
                seen.average_angular_velocity, whole.average_angular_velocity, atol=1e-12
            )


@pytest.mark.parametrize("model", ["locked", "lateral"])
def test_a_locked_swing_leg_changes_nothing_else(biped: Robot, model: str) -> None:
    """ "locked" and "lateral" equal "moving" in double support, in flight, and for the
    stance leg's own joint velocities (only the lifted leg is locked)."""
    locked = BalanceEstimator(biped, EstimatorConfig(swing_leg=model))  # type: ignore[arg-type]
    moving = BalanceEstimator(biped, EstimatorConfig(swing_leg="moving"))
    cases = [(s, c) for s in _standing_states(biped, 3, 8) for c in ((True, True), (False, False))]
    q, v = _leg_velocity_state(biped, "left", 9, body=0.3)
    cases += [((q, _without_leg(biped, v, "right")), (True, False))]  # the left leg stands
    for (q, v), contacts in cases:
        np.testing.assert_array_equal(
            _points(locked.estimate(q, v, contacts)), _points(moving.estimate(q, v, contacts))
        )


def _yawed(q: np.ndarray, psi: float) -> np.ndarray:
    """`q` turned by `psi` about the world z axis (root position and orientation)."""
    Rz = pin.utils.rpyToMatrix(0.0, 0.0, psi)
    out = q.copy()
    out[0:3] = Rz @ q[0:3]
    quat = pin.Quaternion(Rz) * pin.Quaternion(q[6], q[3], q[4], q[5])
    out[3:7] = [quat.x, quat.y, quat.z, quat.w]
    return out


def test_a_laterally_locked_swing_leg_loses_only_its_sideways_momentum(biped: Robot) -> None:
    """swing_leg "lateral": of the lifted leg's momentum A_G[:, s] v_s only the linear part
    across the stance foot's horizontal heading x̂ is removed (the seen h_G keeps its vertical
    and angular parts and its component along x̂ exactly). The ICP (eq. 2.9: r + ṙ/ω0, linear momentum only) shows it exactly: ICP_lateral −
    ICP_moving is the sideways component of ICP_locked − ICP_moving, and nothing along x̂,
    for any yaw of the robot (the stance foot turned 0.2 rad against the pelvis, so the
    pelvis's heading would not do); and every "lateral" point moves rigidly with the yaw."""
    moving = BalanceEstimator(biped, EstimatorConfig(swing_leg="moving"))
    locked = BalanceEstimator(biped, EstimatorConfig(swing_leg="locked"))
    lateral = BalanceEstimator(biped, EstimatorConfig(swing_leg="lateral"))
    model, data = biped.model, biped.model.createData()
    for leg, contacts in (("left", (False, True)), ("right", (True, False))):
        stance = "right" if leg == "left" else "left"
        q0, v = _leg_velocity_state(biped, leg, 5, body=0.3)
        q0[model.joints[model.getJointId(f"{stance}_hip_yaw")].idx_q] = 0.2
        ref = lateral.estimate(q0, v, contacts)
        for psi in (0.0, 0.9, -2.4):
            q = _yawed(q0, psi)
            pin.framesForwardKinematics(model, data, q)
            foot = data.oMf[model.getFrameId(f"{stance}_foot")].rotation[:2, 0]
            pelvis = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()[:2, 0]
            fwd = foot / np.linalg.norm(foot)
            assert abs(fwd[0] * pelvis[1] - fwd[1] * pelvis[0]) > 0.1 * np.linalg.norm(pelvis)
            side = np.array([-fwd[1], fwd[0]])
            m, lk, lt = (s.estimate(q, v, contacts) for s in (moving, locked, lateral))
            hg = lateral.data.hg.vector.copy()  # this state's ccrba
            removed = hg - lateral._seen_momentum(hg, v, *contacts)
            assert np.all(removed[2:] == 0.0) and abs(fwd @ removed[:2]) < 1e-12
            assert abs(side @ removed[:2]) > 0.1  # kg·m/s: the leg's sideways swing
            whole = lk.icp.point[:2] - m.icp.point[:2]
            assert abs(side @ whole) > 0.005 and abs(fwd @ whole) > 0.005  # the leg moves both
            np.testing.assert_allclose(
                lt.icp.point[:2] - m.icp.point[:2], side * (side @ whole), atol=1e-9
            )
            Rz = pin.utils.rpyToMatrix(0.0, 0.0, psi)
            np.testing.assert_allclose(_points(lt), _points(ref) @ Rz.T, atol=1e-9)
            assert _statuses(lt) == _statuses(ref)
            np.testing.assert_allclose(lt.com_velocity, m.com_velocity, atol=1e-12)


def test_swing_leg_parameter_is_read_and_checked() -> None:
    """momentum.swing_leg comes from the parameters (config/estimator.yaml: "moving", the
    thesis); an unknown value is a ConfigError that names the choices."""
    from balance_estimators.errors import ConfigError
    from balance_estimators.suite import config_from_params

    assert estimator_from_yaml(ROOT / "config" / "estimator.yaml").config.swing_leg == "moving"
    assert config_from_params({}).swing_leg == "moving"
    assert config_from_params({"momentum.swing_leg": "locked"}).swing_leg == "locked"
    assert config_from_params({"momentum.swing_leg": "lateral"}).swing_leg == "lateral"
    with pytest.raises(ConfigError, match=r"moving.*locked.*lateral"):
        config_from_params({"momentum": {"swing_leg": "frozen"}})


def test_the_parameter_files_soles_belong_to_their_model() -> None:
    """config/estimator.yaml's feet.*.sole corners are the biped's (feet.sole_model): for
    robot_model humanoid (model:=humanoid in the launch files) the suite takes the humanoid's
    own sole geometry, as with no corners given; for the biped (by name or file) the corners."""
    import yaml

    from balance_estimators.robot import load_robot
    from balance_estimators.suite import config_from_params, soles_apply

    doc = yaml.safe_load((ROOT / "config" / "estimator.yaml").read_text())
    params = doc["estimator_node"]["ros__parameters"]
    assert params["feet"]["sole_model"] == "biped" and soles_apply(params)
    assert config_from_params(params).left_foot.sole is not None
    assert soles_apply({**params, "robot_model": str(ROOT / "sim_bridge/models/biped.xml")})
    humanoid = {**params, "robot_model": "humanoid"}
    assert not soles_apply(humanoid)
    cfg = config_from_params(humanoid)
    assert cfg.left_foot.sole is None and cfg.right_foot.sole is None
    robot = load_robot(ROOT / "sim_bridge" / "models" / "humanoid.xml")
    got = BalanceEstimator(robot, cfg)
    want = BalanceEstimator(robot, EstimatorConfig())
    np.testing.assert_array_equal(got._sole_l, want._sole_l)
    np.testing.assert_array_equal(got._sole_r, want._sole_r)
    biped_soles = BalanceEstimator(robot, config_from_params(params))._sole_l  # the wrong ones
    assert (
        biped_soles.shape != want._sole_l.shape or np.abs(biped_soles - want._sole_l).max() > 0.01
    )
    assert soles_apply({**params, "feet": {**params["feet"], "sole_model": ""}, "robot_model": "x"})


def test_a_second_swing_leg_model_reestimates_single_support_only(biped: Robot) -> None:
    """``with_swing_leg`` gives the suite of another model (None for "" or the same one) and
    ``reestimate`` its estimate of the same state: the other model's points in single support,
    the given result itself (not recomputed) in double support and flight."""
    moving = BalanceEstimator(biped, EstimatorConfig(swing_leg="moving"))
    assert moving.with_swing_leg("") is None and moving.with_swing_leg("moving") is None
    lateral = moving.with_swing_leg("lateral")
    assert lateral is not None and lateral.config.swing_leg == "lateral"
    assert lateral.config == dataclasses.replace(moving.config, swing_leg="lateral")
    q, v = _leg_velocity_state(biped, "left", 5, body=0.3)
    for contacts in ((True, True), (False, False)):
        result = moving.estimate(q, v, contacts)
        assert lateral.reestimate(result, q, v, contacts) is result
    result = moving.estimate(q, v, (False, True))
    again = lateral.reestimate(result, q, v, (False, True))
    np.testing.assert_array_equal(_points(again), _points(lateral.estimate(q, v, (False, True))))
    assert np.abs(_points(again) - _points(result)).max() > 1e-3


def test_a_swing_leg_model_per_estimator(biped: Robot) -> None:
    """A model per estimator, "lateral,sfpe=locked": in single support the SFPE's point
    (and its energy, threshold and α) is the locked suite's, every other point the lateral
    suite's, bit for bit; in
    double support and flight the given result; one model for all is the plain suite, the
    suite's own model for all is None; malformed specs are ConfigErrors that say the form."""
    from balance_estimators.errors import ConfigError
    from balance_estimators.suite import WALKING_SWING_LEG, SwingLegMix, parse_swing_leg

    moving = BalanceEstimator(biped, EstimatorConfig(swing_leg="moving"))
    assert parse_swing_leg(WALKING_SWING_LEG) == ("lateral", {"sfpe": "locked"})
    assert parse_swing_leg(" lateral , sfpe = locked ") == ("lateral", {"sfpe": "locked"})
    assert parse_swing_leg("sfpe=locked") == ("moving", {"sfpe": "locked"})
    mix = moving.with_swing_leg("lateral,sfpe=locked")
    assert isinstance(mix, SwingLegMix)
    assert mix.models == {**dict.fromkeys(ESTIMATORS, "lateral"), "sfpe": "locked"}
    one = moving.with_swing_leg("locked,sfpe=locked")
    assert isinstance(one, BalanceEstimator) and one.config.swing_leg == "locked"
    named = ",".join(f"{n}=locked" for n in ESTIMATORS)
    every = moving.with_swing_leg("moving," + named)  # every estimator named: their model
    assert isinstance(every, BalanceEstimator) and every.config.swing_leg == "locked"
    assert moving.with_swing_leg("moving,icp=moving") is None
    lateral = BalanceEstimator(biped, EstimatorConfig(swing_leg="lateral"))
    locked = BalanceEstimator(biped, EstimatorConfig(swing_leg="locked"))
    q, v = _leg_velocity_state(biped, "left", 5, body=0.3)
    for contacts in ((True, True), (False, False)):
        result = moving.estimate(q, v, contacts)
        assert mix.reestimate(result, q, v, contacts) is result
    result = moving.estimate(q, v, (False, True))
    got = mix.reestimate(result, q, v, (False, True))
    lat, loc = lateral.estimate(q, v, (False, True)), locked.estimate(q, v, (False, True))
    for name in ESTIMATORS:
        want = (loc if name == "sfpe" else lat)._asdict()[name]
        np.testing.assert_array_equal(getattr(got, name).point, want.point)
        assert getattr(got, name)[2:] == want[2:]  # valid, step_needed, status
    assert (got.sfpe_energy, got.sfpe_threshold, got.sfpe_alpha) == (
        loc.sfpe_energy, loc.sfpe_threshold, loc.sfpe_alpha
    )  # fmt: skip
    assert np.abs(loc.sfpe.point - lat.sfpe.point).max() > 1e-3  # the models do differ here
    np.testing.assert_array_equal(got.com_velocity, result.com_velocity)
    for bad in ("frozen", "lateral,sfpe", "lateral,zmp=locked", "sfpe=locked,lateral", "lateral,",
                "lateral,sfpe=locked,sfpe=moving", "lateral,sfpe=frozen"):  # fmt: skip
        with pytest.raises(ConfigError, match=r"expected \"<model>\[,<estimator>=<model>"):
            moving.with_swing_leg(bad)


@pytest.mark.parametrize("name", ["icp", "dcm", "fpe", "fpe3d", "gfpe", "sfpe"])
def test_the_public_functions_refuse_a_non_finite_state(name: str) -> None:
    """NaN in the state: a StateError naming what must be finite (it returned NaN points
    flagged valid with status OK)."""
    from balance_estimators.centroidal import point_mass_state
    from balance_estimators.errors import StateError
    from balance_estimators.ground import FlatGround
    from balance_estimators.support_polygon import support_polygon

    module = __import__(f"balance_estimators.{name}", fromlist=[name])
    fn = getattr(module, name)
    sole = support_polygon(
        [np.array([[-0.1, -0.05, 0], [0.1, -0.05, 0], [0.1, 0.05, 0], [-0.1, 0.05, 0]])]
    )
    state = point_mass_state(30.0, [0.0, 0.0, 0.8], [math.nan, 0.0, 0.0], np.eye(3), np.zeros(3))
    args: dict[str, object] = {
        "icp": {"ground": FlatGround()},
        "dcm": {"ground": FlatGround()},
        "fpe": {"ground": FlatGround()},
        "fpe3d": {"ground": FlatGround()},
        "gfpe": {"cop": None, "support": sole, "ground": FlatGround()},
        "sfpe": {"support": sole, "ground": FlatGround()},
    }[name]
    with pytest.raises(StateError, match="centroidal state must be finite"):
        fn(state, **args)


def test_dcm_refuses_a_time_constant_that_is_not_positive() -> None:
    from balance_estimators.centroidal import point_mass_state
    from balance_estimators.dcm import dcm
    from balance_estimators.errors import ConfigError
    from balance_estimators.ground import FlatGround

    state = point_mass_state(30.0, [0.0, 0.0, 0.8], [0.1, 0.0, 0.0], np.eye(3), np.zeros(3))
    assert dcm(state, FlatGround(), b=0.25).valid
    for b in (0.0, -0.1):
        with pytest.raises(ConfigError, match="b must be > 0"):
            dcm(state, FlatGround(), b=b)


def test_missing_parameters_take_the_library_defaults() -> None:
    """config_from_params({}) is EstimatorConfig() (fpe.plane_frame fell back to "world"
    while the library's default is "base")."""
    from balance_estimators.suite import config_from_params

    got, want = config_from_params({}), EstimatorConfig()
    assert got.fpe_plane_frame == want.fpe_plane_frame
    assert got.angular_momentum == want.angular_momentum
    assert got.fpe_plane_normal == want.fpe_plane_normal and got.gravity == want.gravity
