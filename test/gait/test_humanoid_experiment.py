"""Thesis sections 4.2–4.3 on the bundled humanoid (real MuJoCo + Pinocchio, lockstep).

The humanoid (61.3 kg) stands on its left foot; the pelvis gets an instantaneous Δv along
+x. Sole: x ∈ [−0.11, 0.11] m about its centre, ankle 0.03 m behind the centre; COM height
0.827 m, so ω = √(g/h) ≈ 3.44 s⁻¹ and the ICP x_G + v/ω leaves the toe when v_C > ≈ 0.38 m/s.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from balance_estimators.errors import BalanceError
from balance_estimators.gait.humanoid_experiment import (
    ExperimentConfig,
    first_persistent,
    largest_survived,
    run_disturbance,
)

SMALL = 0.3  # m/s: both momentum references lean back without a step (measured)
LARGE = 0.6  # m/s: neither survives by leaning (measured)
DURATION = 2.0  # s


@pytest.fixture(scope="module")
def sim():
    from sim_bridge.sim import Simulation

    return Simulation("humanoid", keyframe="single_support_left", viewer=False)


@pytest.fixture(scope="module")
def com_small(sim):
    return run_disturbance(SMALL, ExperimentConfig(reference="com", duration=DURATION), sim)


@pytest.fixture(scope="module")
def sfpe_small(sim):
    return run_disturbance(SMALL, ExperimentConfig(reference="sfpe", duration=DURATION), sim)


@pytest.fixture(scope="module")
def com_large(sim):
    return run_disturbance(LARGE, ExperimentConfig(reference="com", duration=DURATION), sim)


def test_first_persistent_counts_consecutive_ticks():
    """The trigger index is the tick at which the flag has held `ticks` times in a row."""
    flags = np.array([True, False, True, True, False, True, True, True, True])
    assert first_persistent(flags, 1) == 0
    assert first_persistent(flags, 2) == 3
    assert first_persistent(flags, 3) == 7
    assert first_persistent(flags, 5) is None


def test_invalid_configuration_is_a_balance_error():
    """Unknown reference, K ≤ 0 and a negative disturbance are rejected, saying what is expected."""
    with pytest.raises(BalanceError, match='"com" or "sfpe"'):
        ExperimentConfig(reference="icp")  # type: ignore[arg-type]
    with pytest.raises(BalanceError, match="gain must be > 0"):
        ExperimentConfig(gain=0.0)
    with pytest.raises(BalanceError, match="controller"):
        ExperimentConfig(controller="torque")
    with pytest.raises(BalanceError, match="Δv ≥ 0"):
        run_disturbance(-0.1)


def test_disturbance_moves_the_com_forward_with_the_stance_sole_at_rest(com_small):
    """The pelvis Δv with the stance leg's joint velocities cancelling the sole's velocity gives
    the whole-body COM a forward velocity below Δv (the stance leg moves slower than the pelvis),
    and the robot starts on its stance foot alone."""
    v0 = com_small.com_velocity0
    assert 0.5 * SMALL < v0[0] < SMALL
    assert abs(v0[1]) < 0.01 * SMALL
    assert com_small.phase[0] == "single"
    # Momentum is m v_C (the measured linear momentum of Fig. 4.9).
    assert np.allclose(com_small.momentum, com_small.mass * com_small.com_velocity)


def test_com_reference_absorbs_a_small_disturbance_with_sfpe_inside(com_small):
    """Fig. 4.7a: Δv = 0.3 m/s is absorbed by leaning. The SFPE, ICP and 3D FPE never leave
    the stance foot, no step is triggered, and the COM comes back to rest over the foot."""
    r = com_small
    assert r.survived and not r.stepped
    for name in ("sfpe", "icp", "fpe3d"):
        assert r.events[name].first_outside is None, name
        assert r.events[name].first_persistent_step is None, name
    centre = r.stance_sole.mean(axis=0)
    assert np.max(r.com[:, 0]) < float(r.stance_sole[:, 0].max())  # G stayed behind the toe
    assert abs(r.com[-1, 0] - centre[0]) < 0.02
    assert r.final_com_speed < 0.1


def test_gfpe_flags_a_step_the_robot_does_not_need(com_small):
    """Section 4.2: without the support polygon (anchor at the projected COP) the GFPE flags
    step_needed while the robot recovers by leaning; the SFPE does not trigger a step."""
    assert com_small.survived
    assert com_small.events["gfpe"].first_step_needed is not None
    assert com_small.events["sfpe"].first_persistent_step is None


def test_sfpe_reference_reacts_from_the_first_tick_com_reference_lags(com_small, sfpe_small):
    """Fig. 4.9: right after the disturbance Ŝ is ahead of the foot centre, so the SFPE-based
    reference m K (S̄ − S) asks for backward momentum at once, while the COM-based one,
    m K (Ḡ − G), starts at zero and grows only as G moves forward."""
    l_sfpe = sfpe_small.momentum_reference[:, 0]
    l_com = com_small.momentum_reference[:, 0]
    assert l_sfpe[0] < 0.0
    assert abs(l_com[0]) < 0.01 * abs(l_sfpe[0])
    # The COM-based reference needs several ticks to reach what the SFPE asked at t = 0.
    k = int(np.flatnonzero(l_com <= l_sfpe[0])[0])
    assert com_small.time[k] > 0.02
    # Both bring the robot back to rest without a step.
    assert sfpe_small.survived and not sfpe_small.stepped


def test_large_disturbance_is_flagged_long_before_the_fall(com_large):
    """Δv = 0.6 m/s exceeds what leaning on the ankle can absorb (v_C ≈ 0.54 m/s > ω·0.11 m):
    the robot falls; ICP, 3D FPE and SFPE are outside the foot with step_needed persistently
    more than 0.5 s before the fall (the warning a stepping controller uses)."""
    r = com_large
    assert not r.survived and r.fell_at is not None
    for name in ("icp", "fpe3d", "sfpe"):
        t = r.events[name].first_persistent_step
        assert t is not None, name
        assert t < r.fell_at - 0.5, name
    # The SFPE's predicted stopping point is further ahead than the ICP at the start
    # (it includes the whole-body energy, eq. 4.14): a longer step is needed than the ICP says.
    assert r.points["sfpe"][0, 0] > r.points["icp"][0, 0]


def test_largest_survived_stops_at_the_first_fall(com_small, com_large):
    """The threshold is the largest Δv below the first fall in increasing Δv."""
    above = dataclasses.replace(com_small, disturbance=0.9)
    assert largest_survived([com_large, com_small]) == pytest.approx(SMALL)
    assert largest_survived([com_large, com_small, above]) == pytest.approx(SMALL)
    assert largest_survived([com_large]) is None


BETWEEN = 0.44  # m/s: between the two measured lean thresholds (COM-based 0.42, SFPE-based 0.44)


def test_sfpe_reference_survives_a_disturbance_the_com_reference_does_not(sim):
    """Figs. 4.7b vs 4.8a: at Δv = 0.44 m/s, with single support at rest before it and no step,
    the COM-based reference falls while the SFPE-based one, which asks for backward momentum
    from the first tick, leans back and brings the COM to rest over the stance foot."""
    cfg = ExperimentConfig(duration=2.5)
    com = run_disturbance(BETWEEN, dataclasses.replace(cfg, reference="com"), sim)
    sfpe = run_disturbance(BETWEEN, dataclasses.replace(cfg, reference="sfpe"), sim)
    assert not com.survived
    assert sfpe.survived and not sfpe.stepped
    assert np.max(sfpe.com[:, 0]) < float(sfpe.stance_sole[:, 0].max())
    assert sfpe.final_com_speed < 0.1


def test_sfpe_step_is_triggered_at_once_and_lands_ahead_of_the_stance_foot(sim):
    """Fig. 4.8b mechanics: for Δv = 0.6 m/s the SFPE stays outside the foot, the step is
    triggered after `step_persistence` ticks, well before the ICP-based robot would fall, and
    the raised foot lands ahead of the stance foot's toe, near the target Ŝ_x (clipped to
    `max_step_length`). Measured: sole centre at x = 0.32 m for a 0.25 m target (the swing
    foot's error is taken at the IK's linearisation point, so servo lag shifts it)."""
    cfg = ExperimentConfig(reference="sfpe", stepping=True, duration=1.0)
    r = run_disturbance(LARGE, cfg, sim)
    assert r.step_time is not None and r.touchdown_time is not None
    assert r.step_time == pytest.approx(r.events["sfpe"].first_persistent_step)
    assert r.step_time < 0.1  # the SFPE flags the step at once (predictive)
    assert r.swing_sole is not None and r.step_target is not None
    centre = r.swing_sole.mean(axis=0)
    assert float(r.stance_sole[:, 0].max()) < centre[0]
    assert abs(centre[0] - r.step_target[0]) < 0.1
    assert r.step_target[0] <= r.points["sfpe"][0, 0]  # the target is Ŝ_x, clipped
    assert "double" in r.phase


def test_qp_controller_lands_the_step_on_its_target(sim):
    """controller="qp" (the momentum reference as a torque-level QP cost, as in the thesis):
    the swing foot is tracked on the measured robot, so the step lands where it was sent
    (measured 1–5 mm from Ŝ_x clipped; the IK loop lands 7 cm past it)."""
    cfg = ExperimentConfig(reference="sfpe", stepping=True, duration=1.0, controller="qp")
    r = run_disturbance(LARGE, cfg, sim)
    assert r.touchdown_time is not None and r.swing_sole is not None
    assert r.step_target is not None
    centre = r.swing_sole.mean(axis=0)
    assert np.linalg.norm(centre[:2] - r.step_target[:2]) < 0.02


def test_qp_controller_absorbs_a_small_disturbance(sim):
    cfg = ExperimentConfig(reference="sfpe", duration=DURATION, controller="qp")
    r = run_disturbance(SMALL, cfg, sim)
    assert r.survived and not r.stepped
    assert r.final_com_speed < 0.1
