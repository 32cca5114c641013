"""The symmetric gait state machine (thesis section 3.2.1) on scripted inputs."""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from pathlib import Path

import numpy as np
import pytest
from gait.gait_factories import SOLE_LOCAL, foot_from_pose, make_foot

from balance_estimators.control.whole_body_ik import IkParameters
from balance_estimators.errors import ConfigError
from balance_estimators.gait.feet import Foot, mean_yaw
from balance_estimators.gait.state_machine import (
    FootGeometry,
    GaitInputs,
    GaitParameters,
    GaitStateMachine,
    ReferenceSample,
)
from balance_estimators.gait.targets import GaitState
from balance_estimators.gait.transitions import TransitionParameters

GEOM = FootGeometry(SOLE_LOCAL)
DT = 0.005
CONFIG = Path(__file__).resolve().parents[2] / "config" / "gait.yaml"


def machine(**kw) -> GaitStateMachine:
    """The machine with `kw` overrides; realigning steps off unless asked for (the scripted
    worlds here leave S between the feet, so a realigning Push would only time out)."""
    kw.setdefault("realign_distance", 0.0)
    return GaitStateMachine(GaitParameters(**kw), GEOM, GEOM)


def gait_inputs(t, left, right, ref, *, step=False, cop=None, cmd=(0.0, 0.0, 0.0), name="sfpe"):
    est = {} if ref is None else {name: ReferenceSample(np.asarray(ref, float), True, step)}
    return GaitInputs(
        time=t,
        com=np.array([0.02, 0.0, 0.42]),
        com_velocity=np.zeros(3),
        left=left,
        right=right,
        cop=None if cop is None else np.asarray(cop, float),
        estimates=est,
        cmd_vel=np.asarray(cmd, float),
    )


def push_cop(targets, left, right, default=None):
    """The COP of the scripted worlds: in the stance foot during Push, else `default`."""
    if targets is not None and targets.state is GaitState.PUSH:
        return (right if targets.stance_foot is Foot.RIGHT else left).centre
    return default


def scripted_feet(targets):
    """The scripted world's soles after a tick: where the targets put them."""
    return (
        foot_from_pose(targets.left_foot.position, targets.left_foot.rotation),
        foot_from_pose(targets.right_foot.position, targets.right_foot.rotation),
    )


def note_state(seen: list[str], targets) -> None:
    """Append the targets' state to `seen` when it changed."""
    if not seen or seen[-1] != targets.state_name:
        seen.append(targets.state_name)


def run_scripted_push(
    sm: GaitStateMachine, ref_after: np.ndarray, t_end: float = 3.0, on_tick=None
):
    """Push from behind at t = 0.1 s: the reference jumps ahead until the foot lands.

    The 'world' tracks the foot targets perfectly (contact when the sole reaches the ground),
    the COP goes into the stance foot during Push, and after landing the reference returns
    to the new support centre.
    """
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    states, targets = [], None
    landed = False
    t = 0.0
    while t < t_end:
        ref = np.array([0.02, 0.0, 0.0]) if t < 0.1 else ref_after
        if landed:
            ref = 0.5 * (left.centre + right.centre)
        cop = push_cop(targets, left, right, 0.5 * (left.centre + right.centre))
        targets = sm.update(
            gait_inputs(t, left, right, ref, step=(t >= 0.1 and not landed), cop=cop)
        )
        if on_tick is not None:
            on_tick(targets)
        if not states or states[-1] != targets.state_name:
            states.append(targets.state_name)
        if targets.state is GaitState.SETTLE:
            landed = True
        left = foot_from_pose(targets.left_foot.position, targets.left_foot.rotation)
        right = foot_from_pose(targets.right_foot.position, targets.right_foot.rotation)
        t += DT
    return states, targets, left, right


def test_push_from_behind_runs_the_full_step_sequence():
    """Stand → Push → Lift → Swing → Drop → Settle → Stand for a reference pushed ahead."""
    sm = machine()
    states, final, _, _ = run_scripted_push(sm, np.array([0.22, 0.0, 0.0]))
    assert states == ["Stand", "Push", "Lift", "Swing", "Drop", "Settle", "Stand"]
    assert sm.steps_taken == 1
    assert final.state is GaitState.STAND


def test_landing_error_is_the_touchdown_sole_centre_minus_the_drop_target():
    """One landing error per footstep: where the sole touched down minus where Drop sent it
    (the scripted world tracks the targets exactly, so it is the few mm of the press-depth
    spline still to go when the sole reaches the ground, along the step)."""
    sm = machine()
    drop_targets: list[np.ndarray] = []

    def on_tick(tg):  # type: ignore[no-untyped-def]
        if tg.state is GaitState.DROP and not drop_targets:
            drop_targets.append(sm._planned_target.copy())

    run_scripted_push(sm, np.array([0.22, 0.0, 0.0]), on_tick=on_tick)
    assert len(sm.footsteps) == len(sm.landing_errors) == 1
    (_, _, landed), (target,) = sm.footsteps[0], drop_targets
    np.testing.assert_allclose(sm.landing_errors[0], (landed - target)[:2], atol=1e-12)
    assert np.linalg.norm(sm.landing_errors[0]) < 0.005


def test_single_support_never_asks_the_com_to_rise():
    """Lift/Swing/Drop: COM height target ≤ measured height (no stance-leg extension → no hop);
    in double support it climbs back towards the Stand height at most max_height_lead above."""
    sm = machine(com_height=0.46)  # above the measured 0.42 m: a rise is wanted everywhere
    rows: list[tuple[GaitState, float]] = []
    run_scripted_push(
        sm,
        np.array([0.22, 0.0, 0.0]),
        on_tick=lambda tg: rows.append((tg.state, tg.com_position[2])),
    )
    single = [z for s, z in rows if s in (GaitState.LIFT, GaitState.SWING, GaitState.DROP)]
    double = [z for s, z in rows if s in (GaitState.STAND, GaitState.SETTLE)]
    assert single and double
    assert max(single) <= 0.42 + 1e-12
    assert min(double) == pytest.approx(0.42 + sm.params.max_height_lead)


def test_tie_goes_to_the_tie_breaker_and_the_step_lands_at_the_tracking_point():
    """Push straight from behind is a tie → left foot (initial tie-breaker) steps ahead."""
    sm = machine()
    _, _, _, right = run_scripted_push(sm, np.array([0.22, 0.0, 0.0]))
    _, foot, where = sm.footsteps[0]
    assert foot is Foot.LEFT
    # Landed in front of the reference (recover_offset ahead), at least min_step_width aside.
    assert where[0] == pytest.approx(0.22 + sm.params.recover_offset, abs=0.03)
    assert where[1] - right.centre[1] >= sm.params.transitions.min_step_width - 0.005


def test_push_to_the_right_side_steps_instead_of_crossing():
    """Reference far right: TakeStep picks the left foot, which would cross → right side-steps."""
    sm = machine()
    run_scripted_push(sm, np.array([0.05, -0.25, 0.0]))
    assert sm.footsteps[0][1] is Foot.RIGHT
    assert sm.footsteps[0][2][1] < -0.07 - 0.05  # the right foot moved out to the right


def test_push_ahead_right_steps_with_the_further_left_foot():
    """Reference ahead, slightly right of centre: the left foot is further and steps (TakeStep)."""
    sm = machine()
    run_scripted_push(sm, np.array([0.22, -0.03, 0.0]))
    assert sm.footsteps[0][1] is Foot.LEFT


@pytest.mark.parametrize("outside_for", [0.02, 0.03])
def test_a_step_needs_s_outside_the_polygon_for_step_confirm_time(outside_for):
    """S 20 cm ahead (outside the support polygon) from t = DT to t = DT + outside_for, then
    back inside: 0.02 s (a push transient) makes no step; step_confirm_time (0.03 s) does,
    and Push starts on the tick the need has lasted that long."""
    sm = machine(filter_time_constant=0.0)
    confirm = sm.params.step_confirm_time
    assert confirm == pytest.approx(0.03)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    inside, outside = [0.02, 0.0, 0.0], [0.2, 0.0, 0.0]
    sm.update(gait_inputs(0.0, left, right, inside))
    last_out = 1 + round(outside_for / DT)  # tick index
    pushed_at = None
    for k in range(1, last_out + 5):
        out = sm.update(gait_inputs(k * DT, left, right, outside if k <= last_out else inside))
        if out.state is GaitState.PUSH and pushed_at is None:
            pushed_at = k
    if outside_for < confirm - 1e-9:
        assert pushed_at is None
    else:
        assert pushed_at == 1 + round(confirm / DT)


def test_leaning_velocity_is_k_times_the_reference_error():
    """Fig. 4.6b: in Stand the COM velocity target is K·(S̄ − S), S̄ the support centre, K = 5."""
    sm = machine(filter_time_constant=0.0)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    s = np.array([0.05, 0.01, 0.0])
    out = sm.update(gait_inputs(0.0, left, right, s))
    centre = 0.5 * (left.centre + right.centre)
    np.testing.assert_allclose(out.com_velocity[:2], 5.0 * (centre - s)[:2], atol=1e-12)
    assert out.state is GaitState.STAND


def test_reference_is_low_pass_filtered():
    """A step in S reaches 1 − e^{−1} of its size after one time constant (first-order filter)."""
    sm = machine(filter_time_constant=0.05, stepping_enabled=False, median_window=1)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    sm.update(gait_inputs(0.0, left, right, [0.0, 0.0, 0.0]))
    out = None
    for k in range(1, 11):
        out = sm.update(gait_inputs(k * DT, left, right, [0.1, 0.0, 0.0]))
    assert out is not None
    assert out.reference_point[0] == pytest.approx(0.1 * (1 - np.exp(-1)), rel=0.05)


def test_walking_estimates_serve_while_walking_only():
    """``GaitInputs.walking_estimates`` (the estimator's walking swing-leg model) are the
    reference while a straight walk is commanded (forward or backward, sideways at most
    ``walking_speed``, 0.02 m/s); standing or walking sideways or diagonally, ``estimates``
    serve; None: ``estimates`` throughout. No filter: the reference is the sample itself."""
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    main = {"icp": ReferenceSample(np.array([0.01, 0.0, 0.0]), True, False)}
    walk = {"icp": ReferenceSample(np.array([0.05, 0.02, 0.0]), True, False)}

    def ref(cmd, walking):
        sm = machine(filter_time_constant=0.0, walk_filter_time_constant=0.0,
                     reference="icp", walk_reference="icp")  # fmt: skip
        inp = dataclasses.replace(
            gait_inputs(0.0, left, right, None, cmd=cmd), estimates=main, walking_estimates=walking
        )
        return sm.update(inp).reference_point[:2]

    np.testing.assert_allclose(ref((0.2, 0.0, 0.0), walk), [0.05, 0.02])
    np.testing.assert_allclose(ref((-0.1, 0.015, 0.0), walk), [0.05, 0.02])  # backward
    np.testing.assert_allclose(ref((0.0, 0.0, 0.0), walk), [0.01, 0.0])
    np.testing.assert_allclose(ref((0.0, 0.1, 0.0), walk), [0.01, 0.0])  # sideways
    np.testing.assert_allclose(ref((0.15, -0.03, 0.0), walk), [0.01, 0.0])  # diagonal
    np.testing.assert_allclose(ref((0.2, 0.0, 0.0), None), [0.01, 0.0])


@pytest.mark.parametrize(("window", "passed"), [(1, True), (5, False)])
def test_a_one_sample_spike_in_s_is_rejected_by_the_running_median(window, passed):
    """No low-pass: one sample 0.2 m off passes straight through with median_window 1 and
    is rejected by a median over 5 samples; the next sample back on the line is followed."""
    sm = machine(filter_time_constant=0.0, median_window=window, stepping_enabled=False)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    for k in range(5):
        sm.update(gait_inputs(k * DT, left, right, [0.01, 0.0, 0.0]))
    out = sm.update(gait_inputs(5 * DT, left, right, [0.2, 0.0, 0.0]))
    assert out.reference_point[0] == pytest.approx(0.2 if passed else 0.01)
    out = sm.update(gait_inputs(6 * DT, left, right, [0.01, 0.0, 0.0]))
    assert out.reference_point[0] == pytest.approx(0.01)


@pytest.mark.parametrize("value", [0, 2.5, True])
def test_a_median_window_that_is_not_a_positive_integer_is_refused(value):
    with pytest.raises(ConfigError, match="median_window must be an integer ≥ 1"):
        GaitParameters(median_window=value)


def test_estimate_timeout_holds_stand_and_reports_it():
    """No estimate for longer than the timeout → Stand, estimate_ok False, status says so."""
    sm = machine(estimate_timeout=0.1)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    sm.update(gait_inputs(0.0, left, right, [0.02, 0.0, 0.0]))
    out = sm.update(gait_inputs(0.05, left, right, None))
    assert out.estimate_ok
    out = sm.update(gait_inputs(0.2, left, right, None))
    assert not out.estimate_ok and out.status == "estimate timeout"
    assert out.state is GaitState.STAND


def test_stepping_disabled_never_leaves_stand_or_lean():
    """With stepping off a reference far outside the support polygon only leans."""
    sm = machine(stepping_enabled=False)
    states, *_ = run_scripted_push(sm, np.array([0.3, 0.0, 0.0]), t_end=1.0)
    assert states == ["Stand"]
    assert sm.steps_taken == 0


def test_walking_command_leans_then_steps_when_falling():
    """Walking: Stand → Lean at once; Lean → Push only when S (from walk_reference, the ICP)
    leaves the support polygon."""
    sm = machine()
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    names = []
    for k in range(60):
        ref = [0.02, 0.0, 0.0] if k < 30 else [0.2, 0.0, 0.0]
        out = sm.update(gait_inputs(k * DT, left, right, ref, cmd=(0.2, 0.0, 0.0), name="icp"))
        if not names or names[-1] != out.state_name:
            names.append(out.state_name)
        if k == 29:
            assert out.state_name == "Lean"
            # S̄ moves with v_cmd: the COM velocity target leads towards +x.
            assert out.com_velocity[0] > 0.0
    assert [s for _, s, _ in sm.transitions_log][:3] == ["Stand", "Lean", "Push"]


@pytest.mark.parametrize("direction", [(1.0, 0.0), (-1.0, 0.0)])
@pytest.mark.parametrize("lead", [0.0, 0.05])
def test_first_walking_step_starts_once_s_is_walk_start_lead_ahead(direction, lead):
    """Walking from rest: Lean → Push as soon as S is walk_start_lead ahead of the support
    centre along v_cmd (forwards, backwards), not before; with 0 the machine leans
    on while S is still inside the support polygon."""
    sm = machine(walk_start_lead=lead)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    u = np.array([*direction, 0.0])
    cmd = tuple(0.2 * u)
    states = []
    for k in range(40):
        ref = np.array([0.02, 0.0, 0.0]) + (0.04 if k < 20 else 0.06) * u  # sole centres at x 0.02
        out = sm.update(gait_inputs(k * DT, left, right, ref, cmd=cmd, name="icp"))
        states.append(out.state_name)
    assert set(states[1:20]) == {"Lean"}  # 0.04 ahead: not yet
    if lead == 0.0:
        assert set(states[20:]) == {"Lean"}  # 0.06 ahead is inside the polygon
    else:
        # as soon as the filtered S passes 0.05 (no confirm time: S is not outside)
        assert states.index("Push") <= 20 + round(0.05 / DT)


@pytest.mark.parametrize("yaw", [0.0, np.pi / 2])
def test_cmd_vel_across_the_heading_is_clipped_and_reported(yaw):
    """cmd_vel is in the walking heading frame (the feet's mean heading at reset): its y is
    walked up to max_lateral_walk_speed (0.15 m/s) at forward speeds up to half of
    lateral_walk_forward_limit (0.2 m/s), less above, none from it on; what is cut off is
    reported. With the feet turned 90°, cmd x leads the COM along world +y."""
    sm = machine(walk_reference="sfpe")
    c, s_ = np.cos(yaw), np.sin(yaw)
    side = np.array([-s_, c])
    left = make_foot(*(0.07 * side), yaw=yaw)
    right = make_foot(*(-0.07 * side), yaw=yaw)
    centre = [0.02 * c, 0.02 * s_, 0.0]
    forward = np.array([c, s_])

    def lean(sm, cmd, k0=0, n=2):
        for k in range(k0, k0 + n):
            out = sm.update(gait_inputs(k * DT, left, right, centre, cmd=cmd, name="sfpe"))
        return out

    out = lean(sm, (0.0, 0.1))  # sideways within the limit: walked, along the heading's left
    assert out.state_name == "Lean" and out.status == "ok"
    v = out.com_velocity[:2]
    assert np.dot(v, side) > 0.0 and abs(np.dot(v, forward)) < 1e-9
    out = lean(sm, (0.0, 0.3), k0=2)  # too fast: clipped to 0.15 and said
    assert out.status == "lateral cmd_vel clipped"
    # fast forward: the lateral part goes (0.2 m/s forward: none; 0.15: half the limit)
    for cmd, kept in (((0.2, 0.1), 0.0), ((0.15, 0.1), 0.075), ((0.1, 0.1), 0.1)):
        fresh = machine(walk_reference="sfpe", max_walk_acceleration=0.0, lean_gain=0.0)
        out = lean(fresh, cmd)
        assert out.status == ("ok" if kept == 0.1 else "lateral cmd_vel clipped")
        np.testing.assert_allclose(out.com_velocity[:2], cmd[0] * forward + kept * side, atol=1e-12)
    ahead = (0.2, 0.01)  # a few degrees off: clipped, not reported
    out = lean(machine(walk_reference="sfpe"), ahead)
    assert out.status == "ok"
    none = machine(walk_reference="sfpe", max_lateral_walk_speed=0.0)  # no sideways walking
    out = lean(none, (0.0, 0.1))
    assert out.state_name == "Stand" and out.status == "lateral cmd_vel clipped"


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_walking_sideways_starts_with_the_lead_foot_stepping_out_by_a_stride(sign):
    """Sideways from rest: once S is walk_start_lead towards v_cmd, the foot on that side
    (the lead foot, not TakeStep's far foot) steps, and its tracking point is at least the
    reset stance width plus the stride (speed × walk_lateral_stride_time) from the stance
    foot."""
    p = GaitParameters(realign_distance=0.0, max_walk_acceleration=0.0)
    sm = GaitStateMachine(p, GEOM, GEOM)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    cmd = (0.0, 0.1 * sign, 0.0)
    out = None
    for k in range(40):
        ref = [0.02, (0.04 if k < 20 else 0.08) * sign, 0.0]
        out = sm.update(gait_inputs(k * DT, left, right, ref, cmd=cmd, name="icp"))
        if out.state_name == "Push":
            break
    assert out is not None and out.state_name == "Push" and k >= 20
    lead, stance = (Foot.LEFT, right) if sign > 0 else (Foot.RIGHT, left)
    assert out.swing_foot is lead
    width = sign * (out.tracking_point[1] - stance.centre[1])
    assert width >= 0.14 + 0.1 * p.walk_lateral_stride_time - 1e-9


@pytest.mark.parametrize("wz", [0.2, -0.2, 1.0])
def test_the_walking_heading_turns_at_the_commanded_yaw_rate(wz):
    """cmd_vel's yaw rate (clipped to max_turn_rate, 0.3 rad/s) turns the walking heading
    while walking (not in Stand without a walking speed, with turning on the spot off);
    cmd x then leads the COM along the turned heading, and a swing foot is sent there with
    that heading."""
    sm = machine(walk_reference="sfpe", turn_step_angle=0.0)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    centre = [0.02, 0.0, 0.0]
    sm.update(gait_inputs(0.0, left, right, centre, cmd=(0.0, 0.0, wz)))
    for k in range(1, 20):  # a yaw rate alone: standing, nothing turns
        out = sm.update(gait_inputs(k * DT, left, right, centre, cmd=(0.0, 0.0, wz)))
    assert out.state_name == "Stand" and sm.heading == 0.0
    rate = float(np.clip(wz, -0.3, 0.3))
    k0 = 20
    sm.update(gait_inputs(k0 * DT, left, right, centre, cmd=(0.1, 0.0, wz)))  # Stand → Lean
    n = 100
    for k in range(k0 + 1, k0 + 1 + n):
        out = sm.update(gait_inputs(k * DT, left, right, centre, cmd=(0.1, 0.0, wz)))
    assert out.state_name == "Lean"
    assert sm.heading == pytest.approx(rate * n * DT, abs=1e-12)
    # S held at rest: v = K (S̄ − S) + v_walk, v_walk along the heading now and S̄ − S its
    # integral along the turn, so v points between the start heading (0) and the heading
    v = out.com_velocity[:2]
    assert 0.3 < np.arctan2(v[1], v[0]) / sm.heading <= 1.0
    # a step (S ahead, out of the polygon; the scripted world follows the targets and puts
    # the COP into the stance foot in Push): the swing foot is sent with the turned heading
    targets = out
    for k in range(k0 + 1 + n, k0 + 1 + n + 400):
        cop = push_cop(targets, left, right, 0.5 * (left.centre + right.centre))
        targets = sm.update(
            gait_inputs(k * DT, left, right, [0.25, 0.0, 0.0], cop=cop, cmd=(0.1, 0.0, wz))
        )
        if targets.state is GaitState.SWING:
            break
        left = foot_from_pose(targets.left_foot.position, targets.left_foot.rotation)
        right = foot_from_pose(targets.right_foot.position, targets.right_foot.rotation)
    assert targets.state is GaitState.SWING
    spline = sm._plans[targets.swing_foot].spline
    assert spline is not None
    assert spline.sample(spline.end_time).yaw == pytest.approx(sm.heading, abs=2 * abs(rate) * DT)
    assert abs(sm.heading) > abs(rate) * n * DT


@pytest.mark.parametrize(
    ("name", "value", "says"),
    [
        ("max_lateral_walk_speed", -0.1, "finite and ≥ 0"),
        ("lateral_walk_forward_limit", float("nan"), "finite and ≥ 0"),
        ("walk_lateral_max_lag", -0.01, "finite and ≥ 0"),
        ("turn_step_angle", -0.3, "finite and ≥ 0"),
        ("turn_tolerance", float("inf"), "finite and ≥ 0"),
        ("walk_lateral_stride_time", 0.0, "> 0"),
    ],
)
def test_sideways_and_turning_parameters_are_checked(name, value, says):
    """The sideways-walking and turning parameters are checked like the others: a clear
    ConfigError naming the parameter, what it must be and what it got."""
    with pytest.raises(ConfigError, match=f"{name} must be {says}"):
        GaitParameters(**{name: value})


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda v: GaitParameters(max_step_length=v), "GaitParameters.max_step_length"),
        (lambda v: GaitParameters(lift_height=v), "GaitParameters.lift_height"),
        (
            lambda v: GaitParameters(transitions=TransitionParameters(ground_height=v)),
            "TransitionParameters.ground_height",
        ),
        (lambda v: IkParameters(max_joint_velocity=v), "IkParameters.max_joint_velocity"),
        (lambda v: IkParameters(limit_margin=v), "IkParameters.limit_margin"),
    ],
)
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_every_float_parameter_must_be_finite(make, name, value):  # type: ignore[no-untyped-def]
    """Float fields without a range check of their own (41 of GaitParameters' were: a NaN
    ground_height set on gait_node at run time published NaN targets) are refused."""
    with pytest.raises(ConfigError, match=f"{re.escape(name)} must be finite; got {value}"):
        make(value)


@pytest.mark.parametrize(
    ("speed", "rate"), [(0.1, 0.3), (0.175, 0.3), (0.3, 0.3 * 2 / 7), (0.4, 0.0)]
)
def test_the_turn_rate_limit_tapers_with_the_forward_command(speed, rate):
    """Walking, the heading turns at max_turn_rate up to half turn_forward_limit (0.35 m/s),
    linearly less above, not at all from the limit on (fast turning walks fell)."""
    sm = machine(walk_reference="sfpe")
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    centre = [0.02, 0.0, 0.0]
    cmd = (speed, 0.0, 0.5)  # asked for more than max_turn_rate
    sm.update(gait_inputs(0.0, left, right, centre, cmd=cmd))  # Stand → Lean
    n = 50
    for k in range(1, 1 + n):
        out = sm.update(gait_inputs(k * DT, left, right, centre, cmd=cmd))
    assert out.state_name == "Lean"
    assert sm.heading == pytest.approx(rate * n * DT, abs=1e-12)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_yaw_rate_alone_turns_on_the_spot_by_turn_steps(sign):
    """Standing with only a yaw rate: the heading turns, but at most turn_step_angle ahead of
    the feet; at rest, turn steps follow (the scripted world tracks the targets, puts S and
    the COP on the stance foot in Push): the foot on the side of the turn first, then the
    feet alternate, each sent to its place in the reset stance turned to the heading about
    the starting support centre, with the heading's yaw. The feet turn on, the support
    centre stays where it was."""
    p = GaitParameters(realign_distance=0.0, max_turn_rate=0.3)
    sm = GaitStateMachine(p, GEOM, GEOM)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    start = 0.5 * (left.centre + right.centre)
    cmd = (0.0, 0.0, 0.3 * sign)
    targets, prev, heading_at_push = None, "Stand", 0.0
    swings: list[tuple[Foot, float, np.ndarray]] = []  # foot, heading, Drop target
    first_push = None
    for k in range(1400):  # 7 s
        S = 0.5 * (left.centre + right.centre)
        if targets is not None and targets.stance_foot is not Foot.NONE:  # Push … Drop
            S = (right if targets.stance_foot is Foot.RIGHT else left).centre
        targets = sm.update(gait_inputs(k * DT, left, right, S, cop=S, cmd=cmd))
        feet_yaw = mean_yaw(
            *(np.arctan2(f.rotation[1, 0], f.rotation[0, 0]) for f in (left, right))
        )
        assert abs(np.remainder(sm.heading - feet_yaw + np.pi, 2 * np.pi) - np.pi) <= (
            p.turn_step_angle + 1e-9
        )
        if targets.state_name == "Push" and prev != "Push":
            first_push = k if first_push is None else first_push
            heading_at_push = sm.heading  # the turn step's goal is fixed here
        if targets.state is GaitState.DROP and prev != "Drop":
            assert targets.status == "turning"
            swings.append((targets.swing_foot, heading_at_push, targets.tracking_point.copy()))
            spline = sm._plans[targets.swing_foot].spline  # put down with the heading's yaw
            assert spline is not None
            assert spline.sample(spline.end_time).yaw == pytest.approx(sm.heading, abs=1e-9)
        prev = targets.state_name
        left = foot_from_pose(targets.left_foot.position, targets.left_foot.rotation)
        right = foot_from_pose(targets.right_foot.position, targets.right_foot.rotation)
    # the first turn step once the heading is turn_tolerance ahead (at rest at once)
    assert first_push == round(p.turn_tolerance / 0.3 / DT) + 1
    assert sm.steps_taken >= 4 and sm.turn_steps == sm.steps_taken
    feet = [f for f, _, _ in swings]
    assert feet[0] is (Foot.LEFT if sign > 0 else Foot.RIGHT)
    assert all(a is not b for a, b in itertools.pairwise(feet))
    for foot, heading, target in swings:
        c, s_ = np.cos(heading), np.sin(heading)
        half = 0.07 * np.array([-s_, c, 0.0]) * (1.0 if foot is Foot.LEFT else -1.0)
        np.testing.assert_allclose(target[:2], (start + half)[:2], atol=1e-9)
    yaw = [np.arctan2(f.rotation[1, 0], f.rotation[0, 0]) for f in (left, right)]
    assert min(sign * y for y in yaw) > 0.5  # both feet have turned
    centre = 0.5 * (left.centre + right.centre)
    np.testing.assert_allclose(centre[:2], start[:2], atol=0.01)


@pytest.mark.parametrize("accel", [0.1, 0.5])
def test_walking_velocity_follows_cmd_vel_at_the_acceleration_limit(accel):
    """Lean while walking, S held at the support centre: the COM velocity target is
    K·(S̄ − S) + v_walk with S̄ − S = ∫ v_walk, v_walk ramping at max_walk_acceleration,
    so it is a·t + K·a·t²/2 (while within max_walk_lead and below cmd_vel); without a
    limit (0) the full cmd_vel feeds forward at once."""
    cmd = (0.3, 0.0, 0.0)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    centre = 0.5 * (left.centre + right.centre)
    sm = machine(
        filter_time_constant=0.0, walk_filter_time_constant=0.0, max_walk_acceleration=accel
    )
    k_gain = sm.params.lean_gain
    sm.update(gait_inputs(0.0, left, right, centre, cmd=cmd, name="icp"))  # Stand → Lean
    for k in range(1, 41):
        t = k * DT
        out = sm.update(gait_inputs(t, left, right, centre, cmd=cmd, name="icp"))
        assert out.state is GaitState.LEAN
        v = min(accel * t, cmd[0])
        # Euler sum of the ramp (S̄ advances by v_walk·dt every tick, this one included)
        lead = sum(min(accel * j * DT, cmd[0]) for j in range(1, k + 1)) * DT
        assert out.com_velocity[0] == pytest.approx(v + k_gain * lead, abs=1e-9)
        assert abs(out.com_velocity[1]) < 1e-9
    sm0 = machine(filter_time_constant=0.0, max_walk_acceleration=0.0)
    sm0.update(gait_inputs(0.0, left, right, centre, cmd=cmd, name="icp"))
    out = sm0.update(gait_inputs(DT, left, right, centre, cmd=cmd, name="icp"))
    assert out.com_velocity[0] == pytest.approx(cmd[0] + k_gain * cmd[0] * DT, abs=1e-9)


def _staggered_push(transfer: float, s_at):
    """Left foot 0.35 m ahead of the right, walking +x after a step (steps_taken = 1, as a
    recovery step leaves it), COP in the left foot from the start; S = s_at(t).
    Returns the stance (left) foot and (t, targets) per tick until Lift or 1.5 s."""
    left, right = make_foot(0.35, 0.07), make_foot(0.0, -0.07)
    sm = machine(
        filter_time_constant=0.0, walk_filter_time_constant=0.0, walk_transfer_distance=transfer
    )
    cmd = (0.2, 0.0, 0.0)
    sm.update(gait_inputs(0.0, left, right, s_at(0.0), cmd=cmd, name="icp"))
    sm.steps_taken = 1
    ticks = []
    for k in range(1, 301):
        t = k * DT
        out = sm.update(gait_inputs(t, left, right, s_at(t), cop=left.centre, cmd=cmd, name="icp"))
        ticks.append((t, out))
        if out.state is GaitState.LIFT:
            break
    return left, ticks


def test_walking_push_from_a_staggered_stance_first_brings_s_onto_the_front_foot():
    """Push with the rear (right) foot while the stance foot is 0.18 m ahead of S: S̄ is the
    stance-foot centre in x and y, the COM velocity target points at it, and Push outlasts
    push_timeout (COP already in the stance foot) until S is within walk_transfer_distance;
    then Lift. With the distance 0, Lift comes at push_timeout as before."""
    p = GaitParameters()
    d = p.walk_transfer_distance
    t_arrive = 0.4  # S moves from midway (0.17) to the stance foot over 0.4 s

    def s_at(t):
        return np.array([0.17 + min(t / t_arrive, 1.0) * 0.18, 0.0, 0.0])

    left, ticks = _staggered_push(d, s_at)
    pushing = [(t, o) for t, o in ticks if o.state is GaitState.PUSH]
    assert pushing and all(o.swing_foot is Foot.RIGHT for _, o in pushing)
    t0 = pushing[0][0]
    for _, o in pushing:
        assert o.desired_reference[:2] == pytest.approx(left.centre[:2], abs=1e-9)
        assert o.com_velocity[0] > 0.0 and o.com_velocity[1] > 0.0
    t_lift, last = ticks[-1]
    assert last.state is GaitState.LIFT
    assert t_lift - t0 > 2 * p.push_timeout
    # Lift on the first tick S is within d of the stance foot (the reference before it was not).
    s_x = s_at(t_lift)[0]
    assert left.centre[0] - s_x <= d < left.centre[0] - s_at(t_lift - DT)[0]

    _, ticks0 = _staggered_push(0.0, s_at)
    t0_push = next(t for t, o in ticks0 if o.state is GaitState.PUSH)
    assert ticks0[-1][1].state is GaitState.LIFT
    assert ticks0[-1][0] - t0_push == pytest.approx(0.0, abs=2 * DT)  # COP in the foot


def test_walking_push_from_a_staggered_stance_times_out():
    """S never gets onto the front foot: Push ends at walk_transfer_timeout."""
    p = GaitParameters()
    _, ticks = _staggered_push(p.walk_transfer_distance, lambda t: np.array([0.17, 0.0, 0.0]))
    t0 = next(t for t, o in ticks if o.state is GaitState.PUSH)
    assert ticks[-1][1].state is GaitState.LIFT
    assert ticks[-1][0] - t0 == pytest.approx(p.walk_transfer_timeout, abs=DT + 1e-9)


def test_walking_push_with_s_behind_both_feet_is_no_transfer():
    """S 3 cm behind the rear heel (pushed backwards while walking): the front (left) foot
    steps back, and although the stance foot is more than walk_transfer_distance ahead of S
    the Push does not wait for S to reach it (it never would): Lift at push_timeout."""
    p = GaitParameters()
    _, ticks = _staggered_push(p.walk_transfer_distance, lambda t: np.array([-0.10, 0.0, 0.0]))
    pushing = [(t, o) for t, o in ticks if o.state is GaitState.PUSH]
    assert pushing and all(o.swing_foot is Foot.LEFT for _, o in pushing)
    assert ticks[-1][1].state is GaitState.LIFT
    assert ticks[-1][0] - pushing[0][0] == pytest.approx(p.push_timeout, abs=DT + 1e-9)


def walk_into_a_right_foot_push(sm, left, right, s_point):
    """Walking at 0.2 m/s with the ICP at `s_point`: tick until Push, which must be the right
    foot's; the targets of that tick."""
    out = None
    for k in range(20):
        out = sm.update(gait_inputs(k * DT, left, right, s_point, cmd=(0.2, 0.0, 0.0), name="icp"))
        if out.state is GaitState.PUSH:
            break
    assert out is not None and out.state is GaitState.PUSH and out.swing_foot is Foot.RIGHT
    return out


@pytest.mark.parametrize("lookahead", [0.0, 0.05])
def test_walking_step_grows_the_lateral_offset_by_the_lip_lookahead(lookahead):
    """Walking, S 17 cm right of the left (stance) foot: in Push the right foot's tracking
    point is S − walk_offset along v_cmd, its offset across v_cmd from the stance foot grown
    to d·e^{T/b}, b = sqrt(z_c/g) (z_c 0.42 m); T = 0 leaves it at S."""
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    sm = machine(
        filter_time_constant=0.0, walk_filter_time_constant=0.0, walk_lateral_lookahead=lookahead
    )
    s_point = np.array([0.2, -0.10, 0.0])
    out = walk_into_a_right_foot_push(sm, left, right, s_point)
    d = s_point[1] - left.centre[1]
    grow = np.expm1(lookahead / np.sqrt(0.42 / 9.81))
    assert out.tracking_point[0] == pytest.approx(0.2 - sm.params.walk_offset, abs=1e-9)
    assert out.tracking_point[1] == pytest.approx(s_point[1] + d * grow, abs=1e-9)


@pytest.mark.parametrize("ahead", [0.27, 0.12])
def test_walking_step_well_ahead_of_the_stance_foot_may_land_near_its_line(ahead):
    """Walking, S 2 cm inside the left (stance) foot's line: a right-foot target that far
    ahead of the left sole (≥ walk_stagger_length along it, the soles cannot touch) lands
    walk_staggered_step_width beside the left foot's line, under S; beside the left sole it
    keeps min_step_width (the walking width)."""
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    sm = machine(
        filter_time_constant=0.0, walk_filter_time_constant=0.0, walk_lateral_lookahead=0.0
    )
    p = sm.params
    s_point = np.array([left.centre[0] + ahead, left.centre[1] - 0.02, 0.0])
    out = walk_into_a_right_foot_push(sm, left, right, s_point)
    along = float(out.tracking_point[0] - left.centre[0])
    assert along == pytest.approx(ahead - p.walk_offset, abs=1e-9)
    staggered = along >= p.walk_stagger_length
    assert staggered == (ahead > 0.2)
    width = p.walk_staggered_step_width if staggered else p.transitions.min_step_width
    assert left.centre[1] - out.tracking_point[1] == pytest.approx(width, abs=1e-9)


@pytest.mark.parametrize("inward_speed", [1.0, 0.0])
def test_walking_inward_swing_lasts_its_lateral_move_over_the_inward_swing_speed(inward_speed):
    """Walking, a right-foot swing 0.2 m towards the left (stance) foot lasts at least
    0.2 m / walk_inward_swing_speed; the same move outwards, or any move with the bound off
    (0), lasts distance / swing_speed."""
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    sm = machine(
        filter_time_constant=0.0,
        walk_filter_time_constant=0.0,
        walk_inward_swing_speed=inward_speed,
    )
    walk_into_a_right_foot_push(sm, left, right, np.array([0.2, -0.10, 0.0]))
    p = sm.params
    move = 0.2
    inwards = sm._swing_duration(Foot.RIGHT, 0.1, right.centre + np.array([0.0, move, 0.0]))
    outwards = sm._swing_duration(Foot.RIGHT, 0.1, right.centre - np.array([0.0, move, 0.0]))
    assert outwards == pytest.approx(move / p.swing_speed, abs=1e-3)
    if inward_speed == 0.0:
        assert inwards == pytest.approx(outwards, abs=1e-9)
    else:
        assert inwards == pytest.approx(move / inward_speed, abs=1e-3)


@pytest.mark.parametrize("keep", [True, False])
def test_walking_swing_foot_keeps_the_reset_heading_not_the_stance_foot_yaw(keep):
    """Walking, the left (stance) foot turned 0.1 rad out and the right one 0.1 rad the other
    way (mean heading 0): with walk_keep_heading the swing foot's goal has the feet's mean
    heading at reset, else it copies the stance foot's yaw (a slip then carries on from step
    to step)."""
    sm = machine(filter_time_constant=0.0, walk_filter_time_constant=0.0, walk_keep_heading=keep)
    left, right = make_foot(0.0, 0.07, yaw=0.1), make_foot(0.0, -0.07, yaw=-0.1)
    s_point = np.array([0.2, -0.10, 0.0])
    out, t = None, 0.0
    while t < 0.5:
        out = sm.update(gait_inputs(t, left, right, s_point, cmd=(0.2, 0.0, 0.0), name="icp"))
        if out.state is GaitState.LIFT:
            break
        t += DT
    assert out is not None and out.state is GaitState.LIFT
    goal = sm._plans[out.swing_foot].sample(t + 1.0).rotation  # the end of the lift spline
    yaw = float(np.arctan2(goal[1, 0], goal[0, 0]))
    stance_yaw = 0.1 if out.stance_foot is Foot.LEFT else -0.1
    assert yaw == pytest.approx(0.0 if keep else stance_yaw, abs=1e-9)


def test_reference_choice_selects_the_named_estimate():
    """reference='icp' reads the 'icp' estimate and reports it; an unknown name is a ConfigError."""
    sm = machine(reference="icp")
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    out = sm.update(gait_inputs(0.0, left, right, [0.03, 0.0, 0.0], name="icp"))
    assert out.reference_estimator == "icp"
    assert out.reference_point[0] == pytest.approx(0.03)
    with pytest.raises(ConfigError, match="one of"):
        GaitParameters(reference="zmp")


def test_walking_takes_s_from_walk_reference_and_standing_from_reference():
    """walk_reference (icp) while cmd_vel asks for walking, reference (sfpe) otherwise;
    "same" keeps reference while walking; unknown names are rejected."""
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)

    def inputs(t, cmd):
        est = {
            "sfpe": ReferenceSample(np.array([0.01, 0.0, 0.0]), True, False),
            "icp": ReferenceSample(np.array([0.03, 0.0, 0.0]), True, False),
        }
        return dataclasses.replace(gait_inputs(t, left, right, None, cmd=cmd), estimates=est)

    sm = machine(filter_time_constant=0.0, walk_filter_time_constant=0.0)
    out = sm.update(inputs(0.0, (0.0, 0.0, 0.0)))
    assert out.reference_estimator == "sfpe" and out.reference_point[0] == pytest.approx(0.01)
    out = sm.update(inputs(DT, (0.2, 0.0, 0.0)))
    assert out.reference_estimator == "icp" and out.reference_point[0] == pytest.approx(0.03)
    same = machine(filter_time_constant=0.0, walk_filter_time_constant=0.0, walk_reference="same")
    out = same.update(inputs(0.0, (0.2, 0.0, 0.0)))
    assert out.reference_estimator == "sfpe" and out.reference_point[0] == pytest.approx(0.01)
    with pytest.raises(ConfigError, match="walking reference must be one of"):
        GaitParameters(walk_reference="zmp")


@pytest.mark.parametrize(("raised", "swings"), [(0.006, True), (0.004, False)])
def test_lift_ends_after_its_spline_once_the_foot_is_off_the_ground(raised, swings):
    """Lift → Swing by ClearOfGround (2 cm) or, after lift_duration, with the sole off the
    ground at least lift_min_clearance (5 mm) up: a foot held 6 mm up swings once the
    spline has run, one held 4 mm up stays in Lift."""
    sm = machine()
    p = sm.params
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    ref = np.array([0.22, 0.0, 0.0])
    t, targets, t_lift = 0.0, None, None
    while t < 1.0:
        cop = push_cop(targets, left, right)
        targets = sm.update(gait_inputs(t, left, right, ref, step=True, cop=cop))
        if targets.state is GaitState.LIFT and t_lift is None:
            t_lift = t
            lifted = make_foot(0.0, 0.07, 0.05 + raised, in_contact=False)
            if targets.swing_foot is Foot.LEFT:
                left = lifted
            else:
                right = make_foot(0.0, -0.07, 0.05 + raised, in_contact=False)
        if t_lift is not None:
            elapsed = t - t_lift
            if elapsed < p.lift_duration - 1e-9:
                assert targets.state is GaitState.LIFT
            elif elapsed > p.lift_duration + DT + 1e-9:
                break
        t += DT
    assert t_lift is not None
    assert (targets.state is GaitState.SWING) is swings
    assert targets.state in (GaitState.LIFT, GaitState.SWING)


def test_drop_returns_to_swing_when_pushed_away():
    """Failure mode 3: the reference jumps 25 cm while the foot drops → back to Swing."""
    sm = machine()
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    t, seen, jumped = 0.0, [], False
    ref = np.array([0.22, 0.0, 0.0])
    targets = None
    while t < 2.0:
        cop = right.centre if (targets is not None and targets.state is GaitState.PUSH) else None
        targets = sm.update(gait_inputs(t, left, right, ref, step=True, cop=cop))
        if targets.state is GaitState.DROP and not jumped:
            ref = ref + np.array([0.0, 0.25, 0.0])
            jumped = True
        if not seen or seen[-1] != targets.state_name:
            seen.append(targets.state_name)
        left = foot_from_pose(targets.left_foot.position, targets.left_foot.rotation)
        right = foot_from_pose(targets.right_foot.position, targets.right_foot.rotation)
        t += DT
    i = seen.index("Drop")
    assert seen[i + 1] == "Swing"


@pytest.mark.parametrize("walking", [True, False])
def test_walking_swing_drops_only_after_walk_min_swing_time(walking):
    """With at_fpe_distance 0.5 m AtFPE holds from the first Swing tick: a recovery step
    (standing, pushed) drops at once, a walking step only walk_min_swing_time (0.06 s) after
    entering Swing, so that a push in a short walking swing can still move the foot."""
    sm = machine(transitions=TransitionParameters(at_fpe_distance=0.5, pushed_away_distance=0.6))
    wait = sm.params.walk_min_swing_time
    assert wait == pytest.approx(0.06)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    cmd, name = ((0.1, 0.0, 0.0), "icp") if walking else ((0.0, 0.0, 0.0), "sfpe")
    ref = np.array([0.1 if walking else 0.22, 0.0, 0.0])
    t, targets, entered = 0.0, None, {}
    while t < 2.0 and GaitState.DROP not in entered:
        cop = push_cop(targets, left, right)
        targets = sm.update(
            gait_inputs(t, left, right, ref, step=not walking, cop=cop, cmd=cmd, name=name)
        )
        entered.setdefault(targets.state, t)
        left = foot_from_pose(targets.left_foot.position, targets.left_foot.rotation)
        right = foot_from_pose(targets.right_foot.position, targets.right_foot.rotation)
        t += DT
    assert GaitState.SWING in entered and GaitState.DROP in entered
    in_swing = entered[GaitState.DROP] - entered[GaitState.SWING]
    if walking:
        assert wait <= in_swing + 1e-9 < wait + DT
    else:
        assert in_swing == pytest.approx(DT)


@pytest.mark.parametrize(
    ("push", "outward", "drops_after"),
    [
        (3.5, True, 0.1),  # pushed outward 0.1 s (10.5 N·s on 30 kg): held up until it ends
        (3.5, False, 0.06),  # pushed inwards: the walk's timing (walk_min_swing_time)
        (2.0, True, 0.06),  # below walk_push_accel (2.5 m/s²): the walk's timing
        (0.0, True, 0.06),
    ],
)
def test_a_walking_swing_pushed_outward_drops_only_once_the_push_is_over(
    push, outward, drops_after
):
    """walk_push_accel: AtFPE holds from the first Swing tick (at_fpe_distance 0.5 m); from
    the Swing entry the COM velocity ramps at `push` m/s² across the heading for 0.1 s with
    the COP under the COM (so the LIPM explains none of it). Pushed outward (towards the swing
    foot) harder than walk_push_accel the foot drops only when the push is over."""
    sm = machine(transitions=TransitionParameters(at_fpe_distance=0.5, pushed_away_distance=0.6))
    assert sm.params.walk_push_accel == pytest.approx(2.5)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    ref = np.array([0.1, 0.0, 0.0])
    t, targets, entered, side = 0.0, None, {}, 0.0
    while t < 2.0 and GaitState.DROP not in entered:
        inp = gait_inputs(
            t, left, right, ref, cop=push_cop(targets, left, right), cmd=(0.1, 0.0, 0.0), name="icp"
        )
        if GaitState.SWING in entered:
            since = t - entered[GaitState.SWING]
            vy = side * push * min(since, 0.1)
            inp = dataclasses.replace(
                inp, com_velocity=np.array([0.0, vy, 0.0]), cop=np.array([0.02, 0.0, 0.0])
            )
        targets = sm.update(inp)
        if targets.state is GaitState.SWING and GaitState.SWING not in entered:
            out = 1.0 if targets.swing_foot is Foot.LEFT else -1.0
            side = out if outward else -out
        entered.setdefault(targets.state, t)
        left, right = scripted_feet(targets)
        t += DT
    in_swing = entered[GaitState.DROP] - entered[GaitState.SWING]
    if drops_after > sm.params.walk_min_swing_time:
        # held: after the push the observer's low-pass (τ) decays by τ / (τ + DT) a tick;
        # the foot drops on the first tick it reads below walk_push_accel
        tau, limit = sm.params.push_observer_time_constant, sm.params.walk_push_accel
        ticks = math.ceil(math.log(push / limit) / math.log((tau + DT) / tau))
        drops_after += ticks * DT
    assert in_swing == pytest.approx(drops_after, abs=1e-6)


@pytest.mark.parametrize("push_accel", [2.5, 0.0])
def test_a_walking_foot_pushed_outward_as_it_drops_swings_again_once_seen_by_the_observer(
    push_accel,
):
    """Pushed outward (4 m/s², COP under the COM) from the first Drop tick on: with
    walk_push_accel the foot swings again, once per step (it then drops when the push is
    over); with the rule off it lands where it was sent."""
    sm = machine(walk_push_accel=push_accel)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    ref = np.array([0.1, 0.0, 0.0])
    t, targets, seen, t_drop, side = 0.0, None, [], None, 0.0
    while t < 2.0 and "Settle" not in seen:
        inp = gait_inputs(
            t, left, right, ref, cop=push_cop(targets, left, right), cmd=(0.1, 0.0, 0.0), name="icp"
        )
        if t_drop is not None:
            vy = side * 4.0 * min(t - t_drop, 0.1)
            inp = dataclasses.replace(
                inp, com_velocity=np.array([0.0, vy, 0.0]), cop=np.array([0.02, 0.0, 0.0])
            )
        targets = sm.update(inp)
        if targets.state is GaitState.DROP and t_drop is None:
            t_drop = t
            side = 1.0 if targets.swing_foot is Foot.LEFT else -1.0
        note_state(seen, targets)
        left, right = scripted_feet(targets)
        t += DT
    after = seen[seen.index("Drop") :]
    assert after == (["Drop", "Swing", "Drop", "Settle"] if push_accel else ["Drop", "Settle"])


@pytest.mark.parametrize("hold", [0.06, 0.0])
def test_a_foot_swung_again_for_a_push_stays_up_walk_push_hold_after_it(hold):
    """Pushed outward (4 m/s², COP under the COM) for 0.1 s from the first Drop tick: the
    foot swings again (once per step) and drops walk_push_hold after the last tick on which
    the observer read the push above walk_push_accel (the next tick with 0)."""
    sm = machine(walk_push_hold=hold)
    limit = sm.params.walk_push_accel
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    ref = np.array([0.1, 0.0, 0.0])
    t, targets, side, last_seen, drops, previous = 0.0, None, 0.0, None, [], None
    while t < 2.0 and len(drops) < 2:
        inp = gait_inputs(
            t, left, right, ref, cop=push_cop(targets, left, right), cmd=(0.1, 0.0, 0.0), name="icp"
        )
        if drops:
            vy = side * 4.0 * min(t - drops[0], 0.1)
            inp = dataclasses.replace(
                inp, com_velocity=np.array([0.0, vy, 0.0]), cop=np.array([0.02, 0.0, 0.0])
            )
        targets = sm.update(inp)
        if targets.state is GaitState.DROP and previous is not GaitState.DROP:
            drops.append(t)  # entered Drop
            side = 1.0 if targets.swing_foot is Foot.LEFT else -1.0
        previous = targets.state
        if drops and side * sm._push_observer.external[1] > limit:
            last_seen = t
        left, right = scripted_feet(targets)
        t += DT
    assert len(drops) == 2 and last_seen is not None  # swung again, then dropped again
    assert drops[1] - last_seen == pytest.approx(hold + DT, abs=1e-6)


@pytest.mark.parametrize(
    ("wait", "height", "lands_after"),
    [
        (0.02, 0.005, 0.10),  # hovering: landed drop_duration (0.08) + 0.02 s into Drop
        (0.0, 0.005, 0.40),  # the rule off: drop_timeout
        (0.02, 0.02, 0.40),  # 2 cm up is not hovering (hover_height 1 cm)
    ],
)
def test_a_walking_foot_that_hovers_as_it_drops_counts_as_landed(wait, height, lands_after):
    """walk_hover_landing: the dropping foot never loads the ground (the robot leans on the
    other one) and stays `height` above it. Within hover_height it counts as landed once the
    Drop spline has run and walk_hover_landing has passed; else only at drop_timeout."""
    sm = machine(walk_hover_landing=wait)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    ref = np.array([0.1, 0.0, 0.0])
    t, targets, entered = 0.0, None, {}
    while t < 3.0 and GaitState.SETTLE not in entered:
        cop = push_cop(targets, left, right)
        targets = sm.update(
            gait_inputs(t, left, right, ref, cop=cop, cmd=(0.1, 0.0, 0.0), name="icp")
        )
        entered.setdefault(targets.state, t)
        left, right = scripted_feet(targets)
        if targets.state is GaitState.DROP:
            swung = targets.swing_foot
            pose = (targets.left_foot if swung is Foot.LEFT else targets.right_foot).position
            hovering = make_foot(pose[0], pose[1], 0.05 + height, in_contact=False)
            left, right = (hovering, right) if swung is Foot.LEFT else (left, hovering)
        t += DT
    in_drop = entered[GaitState.SETTLE] - entered[GaitState.DROP]
    assert lands_after - 1e-9 <= in_drop < lands_after + 2 * DT


def test_config_file_loads_into_parameters():
    """config/gait.yaml (ROS 2 parameter file) maps onto GaitParameters."""
    p = GaitParameters.from_yaml(CONFIG)
    assert p.reference == "sfpe" and p.lean_gain == 5.0
    assert p == GaitParameters()  # the file documents the defaults
    with pytest.raises(ConfigError, match="unknown gait parameters"):
        GaitParameters.from_mapping({"lean_gian": 5.0})
    assert dataclasses.is_dataclass(p)


def _realign_world(sm, pushed_to, t_end=4.0, s_of=None, com_speed=0.0):
    """A scripted recovery step (S jumps to `pushed_to` at 0.1 s until the foot lands, as in
    `run_scripted_push`) leaves the feet off the square reset stance; afterwards S and the COP
    are the support centre, except while there is a stance foot (Push to Drop): then its
    centre (the COM got onto it). The world tracks the foot targets perfectly; `s_of(t, targets, s)` may
    override S. Returns the ticks after the landing and the final feet."""
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    ticks, out, t, landed = [], None, 0.0, False
    while t < t_end:
        s = np.array([0.02, 0.0, 0.0]) if t < 0.1 else np.asarray(pushed_to, float)
        if landed:
            s = 0.5 * (left.centre + right.centre)
            if out.stance_foot is not Foot.NONE:
                s = (right if out.stance_foot is Foot.RIGHT else left).centre
            if s_of is not None:
                s = s_of(t, out, s)
        inp = gait_inputs(t, left, right, s, step=(t >= 0.1 and not landed), cop=s)
        speed = com_speed if landed else 0.0
        out = sm.update(dataclasses.replace(inp, com_velocity=np.array([speed, 0.0, 0.0])))
        if landed:
            ticks.append((t, out))
        landed = landed or out.state is GaitState.SETTLE
        left = foot_from_pose(out.left_foot.position, out.left_foot.rotation)
        right = foot_from_pose(out.right_foot.position, out.right_foot.rotation)
        t += DT
    return ticks, left, right


def _sequence(ticks):
    seq: list[str] = []
    for _, o in ticks:
        if not seq or seq[-1] != o.state_name:
            seq.append(o.state_name)
    return seq


def test_standing_at_rest_off_the_reset_stance_realigns_with_the_front_foot():
    """A recovery step put the left foot ahead: after realign_delay in Stand at rest, Push
    with the front (left) foot and S̄ on the rear foot, then Lift/Swing/Drop/Settle; the left
    foot lands at its reset place beside the right one. Counted as a realigning step, not in
    steps_taken; status "realigning" meanwhile."""
    p = GaitParameters()
    sm = GaitStateMachine(p, GEOM, GEOM)
    ticks, left, right = _realign_world(sm, [0.22, 0.0, 0.0])
    assert sm.footsteps[0][1] is Foot.LEFT and sm.footsteps[0][2][0] > 0.2
    assert _sequence(ticks) == [
        "Settle",
        "Stand",
        "Push",
        "Lift",
        "Swing",
        "Drop",
        "Settle",
        "Stand",
    ]
    t_stand = next(t for t, o in ticks if o.state is GaitState.STAND)
    t_push, first = next((t, o) for t, o in ticks if o.state is GaitState.PUSH)
    assert t_push - t_stand == pytest.approx(p.realign_delay, abs=DT + 1e-9)
    assert first.swing_foot is Foot.LEFT and first.status == "realigning"
    assert first.desired_reference[:2] == pytest.approx(right.centre[:2], abs=1e-9)
    assert sm.realign_steps == 1 and sm.steps_taken == 1
    assert sm.realign_footsteps[0][1] is Foot.LEFT
    assert left.centre[:2] == pytest.approx(right.centre[:2] + np.array([0.0, 0.14]), abs=0.005)
    assert ticks[-1][1].status == "ok"


@pytest.mark.parametrize(
    ("overrides", "com_speed"),
    [({"realign_distance": 0.0}, 0.0), ({}, 0.1), ({"realign_distance": 0.4}, 0.0)],
    ids=["off", "moving", "close-enough"],
)
def test_no_realigning_step_when_off_moving_or_close_enough(overrides, com_speed):
    """realign_distance 0, a COM moving faster than realign_speed, or feet within
    realign_distance of the reset stance: the machine stays in Stand after the recovery."""
    sm = GaitStateMachine(GaitParameters(**overrides), GEOM, GEOM)
    ticks, _, _ = _realign_world(sm, [0.22, 0.0, 0.0], t_end=2.5, com_speed=com_speed)
    assert _sequence(ticks) == ["Settle", "Stand"]
    assert sm.realign_steps == 0


def test_a_push_during_a_realigning_step_makes_it_a_recovery_step():
    """Pushed in the realigning Swing (S jumps 0.25 m ahead, out of the stance foot): the
    step is aimed at S from then on (tracking point in front of it) and counts as a recovery
    step."""
    sm = GaitStateMachine(GaitParameters(), GEOM, GEOM)
    pushed = np.array([0.45, 0.0, 0.0])
    swing_since: list[float] = []

    def s_of(t, out, s):
        if out.state is GaitState.SWING and out.status == "realigning" and not swing_since:
            swing_since.append(t)
        return pushed if swing_since else s

    ticks, _, _ = _realign_world(sm, [0.22, 0.0, 0.0], t_end=3.0, s_of=s_of)
    assert swing_since, "no realigning swing"
    after = [o for t, o in ticks if t > swing_since[0] and o.state is GaitState.SWING]
    assert after and all(o.status == "ok" for o in after)
    assert after[-1].tracking_point[0] > pushed[0]
    # It landed as a recovery step, forward towards S (the realigning target was beside the
    # right foot, x = 0.02; max_step_length bounds it), not as a realigning one.
    t_step, foot, where = sm.footsteps[1]
    assert foot is Foot.LEFT and t_step > swing_since[0] and where[0] > 0.25
    assert all(t > t_step for t, _, _ in sm.realign_footsteps)


@pytest.mark.parametrize(("attempts", "pushes"), [(3, 3), (0, 4)], ids=["limited", "no-limit"])
def test_realigning_pushes_that_time_out_stop_after_realign_attempts(attempts, pushes):
    """S stays at the support centre (the COM never gets onto the stance foot): each
    realigning Push times out after realign_timeout and the machine goes back to Stand; after
    realign_attempts of them in a row it stops trying (0 = tries for ever). 9 s leave room
    for a fourth attempt (each takes realign_delay + realign_timeout = 2 s)."""
    sm = GaitStateMachine(GaitParameters(realign_attempts=attempts), GEOM, GEOM)
    held: list[np.ndarray] = []

    def s_of(t, out, s):
        if out.stance_foot is Foot.NONE:
            held[:] = [s]  # the support centre, also while a realigning Push runs
        return held[0]

    ticks, _, _ = _realign_world(sm, [0.22, 0.0, 0.0], t_end=9.0, s_of=s_of)
    assert _sequence(ticks) == ["Settle", "Stand", *(["Push", "Stand"] * pushes)]
    assert sm.realign_steps == 0 and sm.realign_timeouts == pushes
    assert ticks[-1][1].state is GaitState.STAND


def test_realign_attempts_must_be_a_non_negative_integer():
    for bad in (-1, 1.5, True):
        with pytest.raises(ConfigError, match="realign_attempts"):
            GaitParameters(realign_attempts=bad)


@pytest.mark.parametrize(
    ("distance", "shift", "reswings"),
    [
        (0.03, "out", True),  # pushed outward as the foot drops: back to Swing, once
        (0.03, "in", False),  # inward (towards the stance foot): it lands
        (0.03, "ahead", False),  # along the heading (the SFPE's swing-leg jumps): it lands
        (0.0, "out", False),  # the rule off
    ],
)
def test_a_walking_foot_pushed_outward_as_it_drops_swings_again_once(distance, shift, reswings):
    """walk_pushed_out_distance: walking, S jumps 8 cm (less than pushed_away_distance,
    0.15 m) on the first Drop tick and again on the next Drop tick. Outward across the
    heading, more than 3 cm from the Drop target, it is failure mode 3: Drop → Swing
    towards the new point, at most once per step (the second jump lands it); inward or along
    the heading, or with the rule off, the foot lands where it was sent."""
    sm = machine(
        filter_time_constant=0.0,
        walk_filter_time_constant=0.0,
        walk_pushed_out_distance=distance,
    )
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    ref = np.array([0.1, 0.0, 0.0])
    t, targets, seen, jumps = 0.0, None, [], 0
    while t < 2.0 and "Settle" not in seen:
        cop = push_cop(targets, left, right)
        targets = sm.update(
            gait_inputs(t, left, right, ref, cop=cop, cmd=(0.1, 0.0, 0.0), name="icp")
        )
        if targets.state is GaitState.DROP and (not seen or seen[-1] != "Drop") and jumps < 2:
            side = 1.0 if targets.swing_foot is Foot.LEFT else -1.0
            move = {"out": (0.0, side), "in": (0.0, -side), "ahead": (1.0, 0.0)}[shift]
            ref = ref + 0.08 * np.array([*move, 0.0])
            jumps += 1
        note_state(seen, targets)
        left, right = scripted_feet(targets)
        t += DT
    after = seen[seen.index("Drop") :]
    assert after == (["Drop", "Swing", "Drop", "Settle"] if reswings else ["Drop", "Settle"])
    assert jumps == (2 if reswings else 1)


@pytest.mark.parametrize(
    ("shortcut", "raised", "walking", "next_state"),
    [
        (True, 0.006, True, GaitState.SWING),  # already off the ground: no Lift
        (True, 0.004, True, GaitState.LIFT),  # below lift_min_clearance (5 mm)
        (False, 0.006, True, GaitState.LIFT),  # the shortcut off
        (True, 0.006, False, GaitState.LIFT),  # standing: a recovery step always lifts
    ],
)
def test_a_walking_push_with_the_foot_already_up_swings_at_once(
    shortcut, raised, walking, next_state
):
    """walk_lifted_shortcut: walking, the rear (right) foot of a staggered stance is already
    `raised` off the ground when its Push starts (the stretched rear leg after a long step):
    Push → Swing on the next tick, towards the tracking point, instead of Push → Lift."""
    left = make_foot(0.35, 0.07)
    right = make_foot(0.0, -0.07, 0.05 + raised, in_contact=False)
    sm = machine(
        filter_time_constant=0.0, walk_filter_time_constant=0.0, walk_lifted_shortcut=shortcut
    )
    cmd, name = ((0.2, 0.0, 0.0), "icp") if walking else ((0.0, 0.0, 0.0), "sfpe")
    s_point = np.array([0.55, 0.0, 0.0])  # ahead of the front (left) sole: a step is needed
    states = []
    for k in range(60):
        out = sm.update(
            gait_inputs(
                k * DT, left, right, s_point, step=True, cop=left.centre, cmd=cmd, name=name
            )
        )
        states.append(out.state)
        if out.state in (GaitState.LIFT, GaitState.SWING):
            break
    assert GaitState.PUSH in states and out.swing_foot is Foot.RIGHT
    assert out.state is next_state
    if next_state is GaitState.SWING:
        assert states.index(GaitState.SWING) == states.index(GaitState.PUSH) + 1
        spline = sm._plans[Foot.RIGHT].spline  # flying ahead of the stance foot, 3 cm up
        assert spline is not None
        end = spline.sample(spline.end_time).position
        assert end[0] > left.position[0] + 0.05
        assert max(spline.sample(t).position[2] for t in np.linspace(k * DT, spline.end_time)) > (
            right.position[2] + 0.02
        )


@pytest.mark.parametrize(
    ("rule", "step_needed", "rear_up", "quick"),
    [
        (True, True, True, True),
        (True, True, False, True),
        (True, False, True, False),
        (False, True, True, False),
        (False, True, False, False),
    ],
)
def test_walking_settle_ends_at_once_when_a_step_is_needed(rule, step_needed, rear_up, quick):
    """walk_quick_settle: after a walking step lands, with S beyond the front sole (a step is
    needed) Settle ends on its first tick instead of after settle_duration, whether the rear
    foot has come off the ground (1 cm) or not; with S over the front sole, or the rule off,
    it lasts settle_duration as before."""
    sm = machine(filter_time_constant=0.0, walk_filter_time_constant=0.0, walk_quick_settle=rule)
    p = sm.params
    cmd = (0.2, 0.0, 0.0)
    left, right = make_foot(0.0, 0.07), make_foot(0.0, -0.07)
    s_point = np.array([0.2, 0.0, 0.0])
    t, targets, t_settle = 0.0, None, None
    while t < 2.0:
        cop = push_cop(targets, left, right)
        targets = sm.update(gait_inputs(t, left, right, s_point, cop=cop, cmd=cmd, name="icp"))
        if targets.state is GaitState.SETTLE and t_settle is None:
            t_settle = t
            front = Foot.LEFT if left.centre[0] > right.centre[0] else Foot.RIGHT
            rear = left if front is Foot.RIGHT else right
            x, y, z = rear.position
            lifted = make_foot(x, y, z + 0.01, in_contact=False) if rear_up else rear
            if front is Foot.LEFT:
                right = lifted
            else:
                left = lifted
            stance = left if front is Foot.LEFT else right
            s_point = stance.centre + np.array([0.15 if step_needed else 0.0, 0.0, 0.0])
        elif t_settle is not None and targets.state is not GaitState.SETTLE:
            break
        if t_settle is None:
            left = foot_from_pose(targets.left_foot.position, targets.left_foot.rotation)
            right = foot_from_pose(targets.right_foot.position, targets.right_foot.rotation)
        t += DT
    assert t_settle is not None and targets.state is GaitState.LEAN
    in_settle = t - t_settle
    if quick:
        assert in_settle == pytest.approx(DT)
    else:
        assert p.settle_duration <= in_settle + 1e-9 < p.settle_duration + 2 * DT


@pytest.mark.parametrize("keep", [True, False])
def test_a_walking_push_keeps_its_foot_after_the_first_step(keep):
    """walk_keep_push_foot: walking after a step, the rear (right) foot's Push starts with S
    (0.05, -0.04) m nearer the right foot, where TakeStep would pick the left one. With the
    parameter the right foot pushes and lifts; without it the Push switches to the left
    foot on its first tick."""
    left, right = make_foot(0.1, 0.07), make_foot(0.0, -0.07)
    sm = machine(filter_time_constant=0.0, walk_filter_time_constant=0.0, walk_keep_push_foot=keep)
    cmd, s_point = (0.2, 0.0, 0.0), np.array([0.05, -0.04, 0.0])
    sm.update(gait_inputs(0.0, left, right, s_point, cmd=cmd, name="icp"))
    sm.steps_taken = 1  # (as after a step)
    pushes = []
    for k in range(1, 60):
        out = sm.update(gait_inputs(k * DT, left, right, s_point, cmd=cmd, name="icp"))
        if out.state is GaitState.PUSH:
            pushes.append(out.swing_foot)
        elif pushes:
            break
    assert out.state is GaitState.LIFT
    assert pushes[0] is Foot.RIGHT  # the rear foot along v_cmd
    if keep:
        assert set(pushes) == {Foot.RIGHT} and out.swing_foot is Foot.RIGHT
    else:
        assert pushes[1] is Foot.LEFT and out.swing_foot is Foot.LEFT
