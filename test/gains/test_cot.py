"""Cost of transport (6.3)–(6.4): hybrid dynamics along the step, energy balance, distance."""

from __future__ import annotations

import numpy as np
import pytest

from balance_estimators.errors import GainError
from balance_estimators.gains.cot import cost_of_transport, shoot_step
from balance_estimators.gains.families import Biped5Planar
from balance_estimators.gains.optimizer import SerialExecutor, optimize
from balance_estimators.gains.plotting import forward_points
from balance_estimators.gains.step import step_trajectory, step_waypoints

FAM = Biped5Planar()
STEP = np.array([np.pi / 9, np.pi / 6, np.pi / 24])


def test_step_trajectory_passes_through_waypoints() -> None:
    """The quintic step (6.3) starts at q0, passes qm at T/2 and ends at qf, at rest."""
    q0, qm, qf = step_waypoints(STEP)
    tr = step_trajectory(STEP, np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(tr.q[0], np.vstack([q0, qm, qf]), atol=1e-15)
    np.testing.assert_allclose(tr.qd[0], 0.0, atol=1e-12)


def test_hybrid_dynamics_reaches_end_pose_and_conserves_energy() -> None:
    """Shooting finds q̇p(0) with qp(T) = θp; the actuator work equals the change of total
    mechanical energy (the passive joint does no work), to RK4/trapezoid accuracy."""
    dyn, ok = shoot_step(FAM, FAM.nominal, STEP, n_steps=200)
    assert ok
    assert dyn.qp[0] == pytest.approx(-STEP[0]) and dyn.qp[-1] == pytest.approx(STEP[0], abs=1e-8)
    delta_e = dyn.energy[-1] - dyn.energy[0]
    assert dyn.work == pytest.approx(delta_e, rel=1e-3, abs=1e-3)


def test_step_length_is_distance_between_feet() -> None:
    """d = 2 ll sin θp equals the forward-kinematics distance between the feet at q0."""
    x = FAM.nominal
    tree = FAM.tree(x)
    g = FAM.geometry(x)
    q0 = step_waypoints(STEP)[0]
    org, _ = forward_points(tree, FAM.joint_angles(q0)[0])
    knee = 4
    axis_angle = np.sum(FAM.joint_angles(q0)[0][[0, 1, 3, 4]])
    foot = org[knee] + g.ls * np.array([np.sin(axis_angle), -np.cos(axis_angle), 0.0])
    res = cost_of_transport(x, STEP[None, :], n_steps=60)
    assert abs(foot[1]) < 1e-12  # the swing foot is on the ground
    assert res.distance[0] == pytest.approx(abs(foot[0]), rel=1e-12)
    assert res.reached[0] and np.isfinite(res.cot[0])
    assert res.objective == pytest.approx(-res.cot[0])


def test_cot_objective_through_optimize() -> None:
    """optimize(gain="CoT") runs the CoT objective (6.4) with step parameters as poses."""
    res = optimize("biped5_2d", poses=np.array([STEP]), gain="CoT", seed=0, max_generations=1,
                   population=5, executor=SerialExecutor(), polish=False)  # fmt: skip
    assert np.isfinite(res.objective) and res.evaluations == 10


def test_bad_step_parameters_raise() -> None:
    """Step parameters of the wrong dimension raise GainError naming the poses."""
    with pytest.raises(GainError, match="poses"):
        cost_of_transport(None, np.zeros((2, 4)))


def test_pointwise_reading_is_close_to_integrated_for_a_slow_step() -> None:
    """Both hybrid-dynamics readings give finite CoTs of the same sign and magnitude."""
    a = cost_of_transport(FAM.nominal, STEP[None, :], n_steps=60)
    b = cost_of_transport(FAM.nominal, STEP[None, :], n_steps=60, mode="pointwise")
    assert np.isfinite(a.cot[0]) and np.isfinite(b.cot[0])
    assert np.sign(a.cot[0]) == np.sign(b.cot[0])
    assert abs(b.cot[0]) < 5 * abs(a.cot[0]) and abs(a.cot[0]) < 5 * abs(b.cot[0])
