"""Closed loop in lockstep: real MuJoCo (sim_bridge.Simulation) + estimators + gait + tracking.

Pushes are 0.1 s at the torso centre (thesis section 3.3); the biped weighs about 30 kg, so
an impulse J gives the COM Δv = J / m.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from balance_estimators.gait.runner import Push, run, scenario
from balance_estimators.gait.state_machine import GaitParameters


@pytest.fixture(scope="module")
def sim():
    from sim_bridge.sim import Simulation

    return Simulation("biped", keyframe="standing", viewer=False)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"during": "stance"}, '"time" or "swing"'),
        ({"swing_foot": "both"}, "'any', 'left'"),
        ({"delay": -0.01}, "delay must be a finite time ≥ 0"),
        ({"delay": float("inf")}, "delay must be a finite time ≥ 0"),
        ({"during": "time", "delay": 0.05}, 'delay is for during="swing"'),
    ],
)
def test_a_push_with_an_unknown_phase_or_foot_is_refused_with_the_choices(kwargs, message):
    """Push(during=…, swing_foot=…, delay=…) outside the known values is a ValueError
    naming them."""
    with pytest.raises(ValueError, match=message):
        Push(1.0, (10.0, 0.0, 0.0), **{"during": "swing", **kwargs})


def test_quiet_standing_for_five_seconds_stays_up(sim):
    """No disturbance: 5 s in Stand, COM drifts < 1 cm horizontally and < 1 cm in height."""
    r = run(scenario(duration=5.0), sim)
    assert r.survived and r.steps_taken == 0
    assert set(r.states) == {"Stand"}
    assert np.max(np.linalg.norm(r.com[:, :2] - r.com[0, :2], axis=1)) < 0.01
    assert np.max(np.abs(r.com[:, 2] - r.com[0, 2])) < 0.01


def test_small_push_is_absorbed_by_leaning_without_a_step(sim):
    """60 N × 0.1 s from behind (6 N·s, Δv ≈ 0.2 m/s): no step, SFPE leaning brings it back."""
    r = run(scenario(duration=2.5, pushes=[Push(0.3, (60.0, 0.0, 0.0))]), sim)
    assert r.survived
    assert r.steps_taken == 0 and set(r.states) == {"Stand"}
    # Leaning (Fig. 4.6b) moved the COM backwards against the push before it came to rest.
    assert np.max(r.com[:, 0]) < 0.06
    assert np.linalg.norm(r.com_velocity[-1]) < 0.05


def test_moderate_push_triggers_exactly_one_recovery_step_and_ends_standing(sim):
    """120 N × 0.1 s from behind (12 N·s, Δv ≈ 0.4 m/s): one step, which leaves the left foot
    0.33 m ahead; then, standing at rest, the front foot steps back beside the rear one (one
    realigning step, not counted in steps_taken) and the robot ends standing at rest in its
    reset stance.

    (With the momentum QP, leaning alone absorbs up to 10 N·s from behind; measured
    2026-12-14 with steps: 11–13.5 N·s each one step and at rest (0.5 N·s apart), 14 and
    15 N·s two steps, 14.5 N·s falls after four. With the IK controller the push of this
    test was 10 N·s.)"""
    r = run(scenario(duration=5.0, pushes=[Push(0.3, (120.0, 0.0, 0.0))]), sim)
    assert r.survived, f"fell at {r.fell_at} s after {r.steps_taken} steps"
    assert r.steps_taken == 1
    seq = r.state_sequence
    i = seq.index("Push")
    assert seq[i : i + 6] == ["Push", "Lift", "Swing", "Drop", "Settle", "Stand"]
    assert r.ended_standing
    # The step went forward, in the direction of the push.
    t_step, foot, where = r.footsteps[0]
    assert foot == "left" and where[0] - r.left_foot[0, 0] > 0.25
    # It landed within 5 cm of where it was sent (measured 2026-12-22: 3.3 cm long, along x;
    # the realigning step back has no landing error).
    assert r.landing_errors.shape == (1, 2)
    assert np.linalg.norm(r.landing_errors[0]) < 0.05
    # Then the front foot stepped back to the reset stance.
    assert len(r.realign_footsteps) == 1
    t_back, back_foot, back_where = r.realign_footsteps[0]
    assert back_foot == "left" and t_back > t_step and back_where[0] < where[0] - 0.25
    start = r.right_foot[0, :2] - r.left_foot[0, :2]
    end = r.right_foot[-1, :2] - r.left_foot[-1, :2]
    assert np.linalg.norm(end - start) < GaitParameters().realign_distance


def test_a_run_ending_in_the_step_back_came_to_rest(sim):
    """The same push cut at 2.5 s (the campaign's standing run) ends inside the step back to
    the stance, which starts only after 0.5 s at rest: not ended standing, but came to rest.
    Cut at 0.9 s, right after the recovery step, it had not."""
    push = [Push(0.3, (120.0, 0.0, 0.0))]
    late = run(scenario(duration=2.5, pushes=push), sim)
    assert late.survived and late.steps_taken == 1
    assert late.final_state != "Stand" and not late.ended_standing
    assert late.realigning[-1] and late.came_to_rest
    early = run(scenario(duration=0.9, pushes=push), sim)
    assert early.survived and early.steps_taken == 1
    assert not early.realigning.any() and not early.came_to_rest


def test_stepping_disabled_falls_where_stepping_recovers(sim):
    """Same moderate push with leaning only: the robot falls (a step was really needed)."""
    r = run(scenario(duration=2.0, pushes=[Push(0.3, (120.0, 0.0, 0.0))], stepping=False), sim)
    assert not r.survived
    assert r.steps_taken == 0


def test_ik_controller_recovers_a_moderate_push_with_one_step(sim):
    """The IK + feed-forward controller (controller="ik") closes the same loop: 10 N·s from
    behind, one step, ends standing."""
    r = run(scenario(duration=4.0, pushes=[Push(0.3, (100.0, 0.0, 0.0))], controller="ik"), sim)
    assert r.survived and r.steps_taken == 1 and r.ended_standing
    assert len(r.realign_footsteps) == 1  # and stepped back to the stance


@pytest.mark.parametrize("speed", [0.09, 0.10, 0.11])
def test_walking_run_covers_the_commanded_distance(sim, speed):
    """cmd_vel from 0.5 s to 3.5 s at 0.09–0.11 m/s: the COM covers at least 80 % of the
    commanded distance, stepping, and stays up. The gait ramps the walking velocity up at
    max_walk_acceleration, so the commanded distance is v·T − v²/(2a)."""
    r = run(scenario(duration=3.5, cmd_vel=((0.5, speed, 0.0),)), sim)
    a = GaitParameters().max_walk_acceleration
    assert r.survived
    assert r.com[-1, 0] - r.com[0, 0] > 0.8 * (speed * 3.0 - speed**2 / (2.0 * a))
    assert r.steps_taken >= 3


def test_walking_sideways_covers_the_commanded_distance_and_mirrors(sim):
    """cmd_vel 0.1 m/s sideways (heading frame y) from 0.5 s, 6 s: the robot walks to the
    side without falling, the lead foot first and then the feet alternating; the COM
    covers the commanded distance (ramped: v·T − v²/(2a) = 0.5 m; measured 0.52) within
    ±25 % and stays within 2 cm along the heading (measured 0.3 cm), and −0.1 m/s gives
    the mirrored walk (the biped is left-right symmetric; measured 1e-12)."""
    runs = {vy: run(scenario(duration=6.0, cmd_vel=((0.5, 0.0, vy),)), sim) for vy in (0.1, -0.1)}
    a = GaitParameters().max_walk_acceleration
    commanded = 0.1 * 5.5 - 0.1**2 / (2.0 * a)
    for vy, r in runs.items():
        assert r.survived, f"walking sideways at {vy} m/s fell at {r.fell_at} s"
        labels = [f for _, f, _ in r.footsteps]
        assert len(labels) >= 8
        assert labels[0] == ("left" if vy > 0 else "right")
        assert all(x != y for x, y in itertools.pairwise(labels)), labels
        moved = r.com[-1, :2] - r.com[0, :2]
        assert 0.75 * commanded < np.sign(vy) * moved[1] < 1.25 * commanded
        assert abs(moved[0]) < 0.02
    left, right = runs[0.1], runs[-0.1]
    assert right.steps_taken == left.steps_taken
    np.testing.assert_allclose(right.com[-1, :2], left.com[-1, :2] * [1.0, -1.0], atol=1e-3)


def test_turning_on_the_spot_and_mirrored(sim):
    """A yaw rate alone (±0.3 rad/s from 0.5 s, 8 s): the robot turns on the spot by turn
    steps without falling: at least 5 steps, both feet turned by more than 1 rad the way
    asked (measured 1.17 and 1.48: the steps, about 1.1 s each, reach ≈ 0.17 rad/s), the
    COM within 3 cm of where it started (measured 1.4 cm); the mirrored command gives the
    mirrored turn."""
    runs = {
        wz: run(scenario(duration=8.0, cmd_vel=((0.5, 0.0, 0.0, wz),)), sim) for wz in (0.3, -0.3)
    }
    for wz, r in runs.items():
        assert r.survived, f"turning on the spot at {wz} rad/s fell at {r.fell_at} s"
        assert r.steps_taken >= 5 and r.turn_steps == r.steps_taken
        assert np.all(np.sign(wz) * r.foot_yaw[-1] > 1.0)
        assert np.linalg.norm(r.com[-1, :2] - r.com[0, :2]) < 0.03
    left, right = runs[0.3], runs[-0.3]
    assert right.steps_taken == left.steps_taken
    np.testing.assert_allclose(right.foot_yaw[-1], -left.foot_yaw[-1][::-1], atol=1e-3)
    np.testing.assert_allclose(right.com[-1, :2], left.com[-1, :2] * [1.0, -1.0], atol=1e-3)


def test_walking_turns_at_the_commanded_yaw_rate_and_mirrors(sim):
    """cmd_vel 0.2 m/s forward with ±0.3 rad/s yaw rate from 0.5 s, 6 s: the robot walks a
    curve without falling; the feet end turned by the integrated yaw rate — clipped to
    max_turn_rate tapered at 0.2 m/s forward (turn_forward_limit 0.35: 0.257 rad/s) — (the
    last step landed with the heading of its swing, less than a step ago), the COM has moved
    to the side it turned to, and the mirrored command gives the mirrored walk (the biped
    is left-right symmetric)."""
    runs = {
        wz: run(scenario(duration=6.0, cmd_vel=((0.5, 0.2, 0.0, wz),)), sim) for wz in (0.3, -0.3)
    }
    p = GaitParameters()
    rate = p.max_turn_rate * min(1.0, 2.0 * (1.0 - 0.2 / p.turn_forward_limit))
    assert rate == pytest.approx(0.2571, abs=1e-4)
    turned = rate * (6.0 - 0.5)
    for wz, r in runs.items():
        assert r.survived, f"turning at {wz} rad/s fell at {r.fell_at} s"
        assert r.steps_taken >= 10
        yaw = np.sign(wz) * r.foot_yaw[-1]
        assert np.all(yaw > turned - 0.25) and np.all(yaw < turned + 0.02)
        assert np.sign(wz) * (r.com[-1, 1] - r.com[0, 1]) > 0.3
    left, right = runs[0.3], runs[-0.3]
    assert right.steps_taken == left.steps_taken
    np.testing.assert_allclose(right.foot_yaw[-1], -left.foot_yaw[-1][::-1], atol=1e-3)
    np.testing.assert_allclose(right.com[-1, :2], left.com[-1, :2] * [1.0, -1.0], atol=1e-3)


def test_walking_at_0_3_m_s_for_20_s_stays_up(sim):
    """The issue's walking target: cmd_vel 0.3 m/s from 0.5 s, 20 s simulated — no fall, and
    the COM covers at least 90 % of the commanded (ramped) distance v·T − v²/(2a)."""
    speed, t_walk = 0.3, 19.5
    r = run(scenario(duration=20.0, cmd_vel=((0.5, speed, 0.0),)), sim)
    a = GaitParameters().max_walk_acceleration
    assert r.survived, f"fell at {r.fell_at} s after {r.steps_taken} steps"
    assert r.com[-1, 0] - r.com[0, 0] > 0.9 * (speed * t_walk - speed**2 / (2.0 * a))
    assert r.steps_taken >= 30


@pytest.mark.parametrize("transfer", [0.08, 0.0])
def test_walking_starts_from_the_staggered_stance_a_recovery_step_leaves(sim, transfer):
    """12 N·s from behind: one recovery step leaves the feet 0.33 m apart along x. Walking
    at 0.2 m/s from there: with ``walk_transfer_distance`` (default 0.08 m) Push first brings
    the COM over the front foot and the robot walks, covering ≥ 80 % of the commanded
    (ramped) distance; without it (0) the rear foot lifts with the COM 17 cm behind the
    front foot and the robot falls back (the bug this parameter fixes) or, when it catches
    itself, does not walk the distance (measured 2026-12-14: 12 N·s, 0.40 m of 0.70;
    13 and 15 N·s fell at 3.4 s). The case without it runs without staggered steps too
    (``walk_stagger_length`` 1 m): with them the rear foot, lifted early, lands narrow in
    front under the COM, and this walk covered 0.81 m (measured 2026-12-24; 0.49 m without)."""
    speed, t_walk, t_end = 0.2, 2.5, 7.0
    gait: dict[str, float] = {"walk_transfer_distance": transfer, "realign_distance": 0.0}
    if transfer == 0.0:
        gait["walk_stagger_length"] = 1.0
    r = run(
        scenario(
            duration=t_end,
            pushes=[Push(0.3, (120.0, 0.0, 0.0))],
            cmd_vel=((t_walk, speed, 0.0),),
            # (no realigning step: the test walks from the staggered stance itself)
            gait=gait,
        ),
        sim,
    )
    i = int(np.searchsorted(r.time, t_walk))
    assert sum(1 for t, _, _ in r.footsteps if t < t_walk) == 1
    assert abs(r.left_foot[i, 0] - r.right_foot[i, 0]) > 0.25  # staggered
    a = GaitParameters().max_walk_acceleration
    commanded = speed * (t_end - t_walk) - speed**2 / (2.0 * a)
    walked = r.survived and r.com[-1, 0] - r.com[i, 0] > 0.8 * commanded
    if transfer == 0.0:
        assert not walked
        return
    assert r.survived, f"fell at {r.fell_at} s after {r.steps_taken} steps"
    assert walked and r.steps_taken >= 8


def first_step_after_the_push(r):
    """(foot, landing position) of the first footstep after a run's one push."""
    ((t_push, _, _),) = r.pushes
    return next((f, w) for t, f, w in r.footsteps if t > t_push)


def assert_left_catch(r, caught: bool, outside: float) -> None:
    """After a push to the left in a left swing, the left foot lands first: `caught`, more
    than `outside` [m] out (the walk puts it at 0.05 m) and the robot walks on; else at the
    walking width (< 0.06 m), and the robot falls."""
    foot, where = first_step_after_the_push(r)
    assert foot == "left"
    if not caught:
        assert where[1] < 0.06 and not r.survived
        return
    assert r.survived, f"fell at {r.fell_at} s after {r.steps_taken} steps"
    assert where[1] > outside


# The counterfactuals below were measured before the walking rules of sessions 19-20, with
# which some of those cells survive without the rule under test; they turn them off.
LATER_WALKING_RULES_OFF = {
    "walk_lifted_shortcut": False,
    "walk_keep_push_foot": False,
    "walk_quick_settle": False,
    "walk_pushed_out_distance": 0.0,
    "walk_push_accel": 0.0,
}


def walk_pushed_mid_swing(sim, after, force, foot, duration, gait, delay=0.0, **kw):
    """Walking at 0.1 m/s (from 0.3 s), pushed 0.1 s with `force` [N] `delay` seconds after
    the first Swing entry of `foot` ("any": either) after `after` seconds; the run, `duration`
    long, with GaitParameters `gait` and further `Scenario` fields `kw`."""
    return run(
        scenario(
            duration=duration,
            pushes=[Push(after, force, 0.1, during="swing", swing_foot=foot, delay=delay)],
            cmd_vel=((0.3, 0.1, 0.0),),
            gait=gait,
            **kw,
        ),
        sim,
    )


@pytest.mark.parametrize("min_swing", [0.06, 0.0])
def test_walking_survives_10_5_Ns_from_the_side_in_a_left_swing(sim, min_swing):
    """The issue's mid-swing target in one cell: walking at 0.1 m/s, 105 N × 0.1 s (10.5 N·s,
    Δv = 0.35 m/s) to the left in the first left swing after 3 s. With walk_min_swing_time
    (default 0.06 s) the swing stays in the air while the push moves S, the left foot lands
    outwards (> 9 cm; the walk puts it at 5 cm) and the robot walks on. Without it (0) the
    foot dropped 25 ms into the swing, landed at the walking width before the push had moved
    S, and the robot fell (measured 2026-12-24: landed at y 0.045 m, fell at 3.9 s). Since
    walk_lifted_shortcut the right foot catches that with a quick second step (survived), so
    the counterfactual turns session 19's rules off."""
    gait: dict[str, float | bool] = {"walk_min_swing_time": min_swing}
    if min_swing == 0.0:
        gait.update(LATER_WALKING_RULES_OFF)
    r = walk_pushed_mid_swing(sim, 3.0, (0.0, 105.0, 0.0), "left", 5.5, gait)
    assert_left_catch(r, caught=min_swing > 0.0, outside=0.09)


@pytest.mark.parametrize("stagger", [0.19, 1.0])
def test_walking_survives_10_5_Ns_towards_the_stance_side_in_the_first_swing(sim, stagger):
    """Another mid-swing target cell: walking at 0.1 m/s, 10.5 N·s forwards and to the right
    (315°) in the first left swing, towards the right (stance) foot. The left foot, already
    ahead of the right sole, lands near the right foot's line under S
    (walk_stagger_length 0.19 m) and the walk goes on. Kept at the walking width
    (walk_stagger_length 1 m: never) it landed 12 cm left of the right foot, the right foot
    (22 cm behind) took 0.46 s to step out and the robot fell (measured 2026-12-24, before
    walk_lifted_shortcut; with it the robot survives that landing too, 12.1 cm wide, so the
    counterfactual turns session 19's rules off)."""
    c = 105.0 / np.sqrt(2.0)
    gait: dict[str, float | bool] = {"walk_stagger_length": stagger}
    if stagger == 1.0:
        gait.update(LATER_WALKING_RULES_OFF)
    r = walk_pushed_mid_swing(sim, 1.0, (c, -c, 0.0), "left", 3.5, gait)
    foot, where = first_step_after_the_push(r)
    assert foot == "left"
    width = where[1] - r.right_foot[0, 1]
    if stagger == 1.0:
        assert width > 0.11 and not r.survived
        return
    assert r.survived, f"fell at {r.fell_at} s after {r.steps_taken} steps"
    assert width < 0.08


def inward_foot_speed(r, foot):
    """Largest speed [m/s] of a foot towards the other foot's side (across the heading x)."""
    y = (r.left_foot if foot == "left" else r.right_foot)[:, 1]
    v = np.diff(y) / np.diff(r.time)
    return float(np.max(-v if foot == "left" else v))


@pytest.mark.parametrize("inward_speed", [1.0, 0.0])
def test_walking_survives_10_5_Ns_from_the_right_in_a_right_swing(sim, inward_speed):
    """A mid-swing target cell: walking at 0.1 m/s, 10.5 N·s to the left in the first right
    swing after 3 s, towards the left (stance) foot. The right foot lands, the left one
    catches the push outwards, and the right foot then steps 20 cm inwards to its place
    beside S. With walk_inward_swing_speed 1.0 m/s that swing lasts 0.2 s (the foot at most
    1.95 m/s inwards) and the walk goes on. Unbounded (0) it took 0.13 s (3.0 m/s), the leg's
    reaction (8.2 of 30 kg) threw S to the right, past the landed foot, and the robot fell
    (measured 2026-12-24: fell at 4.9 s, before session 19's rules; with walk_lifted_shortcut
    the steps after the push go otherwise, and with walk_keep_push_foot the robot survives
    even the fast inward swing). The counterfactual also walks on the thesis's moving swing
    leg throughout (``walking_swing_leg=""``): with the default walking points, whose swing
    leg's sideways momentum is locked, the inward swing after this push peaks at 0.9 m/s and
    the unbounded rule has nothing to bound."""
    gait: dict[str, float | bool] = {"walk_inward_swing_speed": inward_speed}
    kw = {}
    if inward_speed == 0.0:
        gait.update(LATER_WALKING_RULES_OFF)
        kw["walking_swing_leg"] = ""
    r = walk_pushed_mid_swing(sim, 3.0, (0.0, 105.0, 0.0), "right", 6.0, gait, **kw)
    fastest = inward_foot_speed(r, "right")
    if inward_speed == 0.0:
        assert fastest > 2.5 and not r.survived
        return
    assert r.survived, f"fell at {r.fell_at} s after {r.steps_taken} steps"
    assert fastest < 2.2


@pytest.mark.parametrize("push_accel", [2.5, 0.0])
def test_a_walking_push_late_in_the_swing_holds_the_foot_up_until_it_lands_outside(sim, push_accel):
    """A target cell pushed late: walking at 0.1 m/s, 10.5 N·s to the left 0.06 s after the
    first Swing entry of the walk (the left foot's; its swing lasts 0.12 s from there to
    touchdown). With walk_push_accel (2.5 m/s²) the push observer sees the push, the foot
    stays up until it is over and lands outside where it takes the COM (y 0.23 m, measured
    2026-12-25) and the walk goes on. Without it the foot dropped as the push began, landed at
    the walking width (y 0.047) with S on its way past that sole's outer edge, the right foot
    could not step across, and the robot fell (at 2.5 s)."""
    r = walk_pushed_mid_swing(
        sim, 1.0, (0.0, 105.0, 0.0), "any", 4.0, {"walk_push_accel": push_accel}, delay=0.06
    )
    assert_left_catch(r, caught=push_accel > 0.0, outside=0.15)


@pytest.mark.parametrize("push_accel", [2.5, 0.0])
def test_a_diagonal_walking_push_late_in_the_swing_is_seen_as_a_push(sim, push_accel):
    """The ICP walker's last failing target cell: walking at 0.1 m/s, 10.5 N·s from 45°
    (forwards and to the left) 0.06 s after the first Swing entry (the left foot's). Across
    the heading that push is 105 N · sin 45° / 30 kg = 2.47 m/s²; the push observer with the
    measured angular momentum reads about 3.6 (the push at the torso also turns the body) as
    the foot drops, the foot swings again, lands outside (y 0.19 m, measured 2026-12-25) and
    the walk goes on. Without the rule it lands at the walking width (y 0.046), the right
    foot is put down beside it as the wrong foot, the left one cannot lift with the COM over
    it, and the robot falls (at 2.45 s; the LIPM form of the observer read 2.3 and missed
    the push the same way)."""
    f = 105.0 * math.sqrt(0.5)
    r = walk_pushed_mid_swing(
        sim, 1.0, (f, f, 0.0), "any", 4.0, {"walk_push_accel": push_accel}, delay=0.06
    )
    assert_left_catch(r, caught=push_accel > 0.0, outside=0.15)


@pytest.mark.parametrize("hold", [0.06, 0.0])
def test_the_sfpe_walkers_foot_swung_again_for_a_push_waits_for_the_sfpe_to_move_out(sim, hold):
    """A target cell of the SFPE walker: 10.5 N·s from 45° 0.06 s into a steady left swing
    after 3 s. The observer sees the push as the foot drops and it swings again; the SFPE
    stays near the COM's y while the push lasts. With walk_push_hold (0.06 s) the foot stays
    up after the push, follows the SFPE out and lands outside (y 0.23 m, measured
    2026-12-25); dropped as the push ended (0) it landed at the walking width (y 0.04) and
    the robot fell (at 4.9 s). On the walking points the rule was measured with: the SFPE
    with the leg's sideways momentum removed ("lateral"; since 2026-12-25 the SFPE walker's
    default walking SFPE locks the whole leg, with which this cell survives and lands at
    y 0.085 m)."""
    f = 105.0 * math.sqrt(0.5)
    r = walk_pushed_mid_swing(
        sim,
        3.0,
        (f, f, 0.0),
        "left",
        5.5,
        {"walk_reference": "sfpe", "walk_push_hold": hold},
        delay=0.06,
        reference="sfpe",
        walking_swing_leg="lateral",
    )
    assert_left_catch(r, caught=hold > 0.0, outside=0.15)


@pytest.mark.parametrize(
    ("hover_landing", "walking_points"),
    [
        (0.02, "lateral"),
        pytest.param(
            0.02,
            "lateral,sfpe=locked",
            marks=pytest.mark.xfail(
                strict=True, reason="the SFPE walker's default walking SFPE loses this cell"
            ),
        ),
    ],
)
def test_a_walking_foot_put_down_beside_a_leaning_robot_lands_without_loading(
    sim, hover_landing, walking_points
):
    """A target cell of the SFPE walker: 10.5 N·s from 315° (forward and to the right) in a
    steady right swing after 3 s. After the catch the right foot, which cannot step across,
    is put down where it is while the robot leans on the left foot: it touches the ground
    without loading it. With walk_hover_landing (0.02 s) it counts as landed once its Drop
    spline has run and the walk goes on. Without it (0) that Drop waited for the 0.4 s drop
    timeout, twice, while the COM drifted out, and the robot fell (measured 2026-12-25: at
    5.0 s); since session 27's SFPE root fixes this cell survives without it too (the
    counter-case is no longer asserted). On the walking points the rule was measured with
    ("lateral"): with the SFPE walker's default since 2026-12-25, the whole leg locked for
    the SFPE, this cell falls (at 4.79 s; one of the 5 of 72 target cells that walker loses,
    README "The gait targets of issue 5 at a glance": a strict xfail, so a fix shows)."""
    J = 105.0 / math.sqrt(2.0)
    r = walk_pushed_mid_swing(
        sim,
        3.0,
        (J, -J, 0.0),
        "right",
        8.0,
        {"walk_reference": "sfpe", "walk_hover_landing": hover_landing},
        reference="sfpe",
        walking_swing_leg=walking_points,
    )
    assert r.survived, f"fell at {r.fell_at} s"


@pytest.mark.parametrize("direction", [90.0, 270.0])
def test_sideways_push_of_15_Ns_is_caught_by_a_side_step_of_the_loaded_foot(sim, direction):
    """150 N × 0.1 s from the side (15 N·s, Δv = 0.5 m/s, the issue's standing target; leaning
    alone falls from 15 N·s sideways): the push tips the robot onto the loaded foot and the
    other foot hovers; that foot goes down and the loaded one side-steps outwards, once; at
    rest the other foot then closes the 0.28 m wide stance (one realigning step) and the
    robot ends standing."""
    side = 1.0 if direction == 90.0 else -1.0
    r = run(scenario(duration=5.0, pushes=[Push(0.3, (0.0, side * 150.0, 0.0))]), sim)
    assert r.survived, f"fell at {r.fell_at} s after {r.steps_taken} steps"
    assert r.steps_taken == 1 and r.ended_standing
    _, foot, where = r.footsteps[0]
    assert foot == ("left" if side > 0 else "right")
    assert side * where[1] > 0.15  # outwards from 0.07 m
    ((_, back, _),) = r.realign_footsteps
    assert back == ("right" if side > 0 else "left")
    width = abs(r.left_foot[-1, 1] - r.right_foot[-1, 1])
    assert abs(width - abs(r.left_foot[0, 1] - r.right_foot[0, 1])) < 0.03


def test_with_the_swing_leg_locked_the_sfpe_walker_s_first_step_lands_where_it_was_sent(sim):
    """``swing_leg="locked"`` (EstimatorConfig): the SFPE walker's first step from rest. With
    the whole robot's momentum the SFPE jumps ahead as the swing leg accelerates forward and
    the foot, chasing it, lands long (measured 2026-12-24: 6.2 cm past its Drop target; 3.4 cm
    since session 27's SFPE root fixes); with the lifted leg held still in the estimate it
    lands 0.4 cm off."""
    walk = {"duration": 2.2, "cmd_vel": ((0.3, 0.1, 0.0),), "reference": "sfpe"}
    gait = {"walk_reference": "sfpe"}
    first = {}
    for leg in ("moving", "locked"):
        r = run(scenario(**walk, gait=gait, swing_leg=leg, walking_swing_leg=""), sim)
        assert r.survived and r.steps_taken >= 1, leg
        first[leg] = float(np.linalg.norm(r.landing_errors[0]))
    assert first["locked"] < 0.015
    assert first["moving"] > 0.03 and first["moving"] > 4.0 * first["locked"]


def test_stop_on_error_returns_what_ran_with_the_error(sim, monkeypatch):
    """Injected failure (the simulation's step is monkeypatched to raise SimError from
    0.5 s): with ``stop_on_error`` the run ends there and returns its samples so far with
    the error (type: message) and its time, not survived; without it the error propagates."""
    from balance_estimators.errors import SimError

    real_step = type(sim).step

    def failing(self, n=1):  # type: ignore[no-untyped-def]
        if self.time >= 0.5:
            raise SimError("injected: the physics went unstable")
        return real_step(self, n)

    monkeypatch.setattr(type(sim), "step", failing)
    r = run(scenario(duration=2.0, stop_on_error=True), sim)
    assert r.error == "SimError: injected: the physics went unstable"
    assert r.error_at == pytest.approx(0.5, abs=0.006) and not r.survived and r.fell_at is None
    assert len(r.time) == len(r.states) == len(r.com) and r.time[-1] == pytest.approx(
        0.5, abs=0.006
    )
    with pytest.raises(SimError, match="injected"):
        run(scenario(duration=2.0), sim)
