"""Transition functions (thesis section 3.2.1) and failure modes (3.3.1) on constructed states."""

from __future__ import annotations

import dataclasses

import numpy as np
from gait.gait_factories import make_foot
from hypothesis import given, settings
from hypothesis import strategies as st

from balance_estimators.gait import transitions as tr
from balance_estimators.gait.feet import Foot, mean_yaw, signed_distance_inside

LEFT = make_foot(0.0, 0.07)
RIGHT = make_foot(0.0, -0.07)
CENTRE_L = LEFT.centre  # (0.02, 0.07, 0)


def inputs(**kw) -> tr.TransitionInputs:
    base = dict(
        left=LEFT,
        right=RIGHT,
        reference_point=np.array([0.02, 0.0, 0.0]),
        reference_step_needed=False,
        tracking_point=np.array([0.02, 0.0, 0.0]),
        cop=np.array([0.02, 0.0, 0.0]),
        commanded_velocity=np.zeros(3),
    )
    base.update(kw)
    return tr.TransitionInputs(**base)


def test_take_step_picks_the_foot_further_from_the_reference():
    """TakeStep(F): reference on the right of the body → the left foot is further and steps."""
    inp = inputs(reference_point=np.array([0.2, -0.15, 0.0]))
    assert tr.take_step(Foot.LEFT, inp)
    assert not tr.take_step(Foot.RIGHT, inp)


def test_take_step_tie_is_decided_by_the_tie_breaker_not_by_evaluation_order():
    """Failure mode 1: equidistant reference (push from behind) → exactly the tie-breaker steps."""
    for breaker in (Foot.LEFT, Foot.RIGHT):
        inp = inputs(reference_point=np.array([0.25, 0.0, 0.0]), tie_breaker=breaker)
        assert tr.take_step(breaker, inp)
        assert not tr.take_step(breaker.other, inp)


@settings(max_examples=80, deadline=None)
@given(x=st.floats(-0.5, 0.5), y=st.floats(-0.5, 0.5))
def test_take_step_is_true_for_exactly_one_foot(x, y):
    """For any reference point exactly one of TakeStep(left), TakeStep(right) is active."""
    inp = inputs(reference_point=np.array([x, y, 0.0]))
    assert tr.take_step(Foot.LEFT, inp) != tr.take_step(Foot.RIGHT, inp)


def test_cop_in_foot_requires_the_margin_inside_the_sole():
    """COPInFoot(F): COP 2 cm inside the left sole is in it; 0.5 cm inside is not (margin 1 cm)."""
    deep = np.array([CENTRE_L[0], 0.07 + 0.05 - 0.02, 0.0])
    shallow = np.array([CENTRE_L[0], 0.07 + 0.05 - 0.005, 0.0])
    assert tr.cop_in_foot(Foot.LEFT, inputs(cop=deep))
    assert not tr.cop_in_foot(Foot.LEFT, inputs(cop=shallow))
    assert not tr.cop_in_foot(Foot.RIGHT, inputs(cop=deep))
    assert not tr.cop_in_foot(Foot.LEFT, inputs(cop=None))


def test_clear_of_ground_needs_every_corner_above_the_clearance():
    """ClearOfGround(F): a flat foot 3 cm up is clear; toe-down pitched foot 3 cm up is not."""
    up = make_foot(0.0, 0.07, 0.08, in_contact=False)
    toe_down = make_foot(0.0, 0.07, 0.08, in_contact=False, pitch=0.3)
    assert tr.clear_of_ground(Foot.LEFT, inputs(left=up))
    assert not tr.clear_of_ground(Foot.LEFT, inputs(left=toe_down))
    assert not tr.clear_of_ground(Foot.LEFT, inputs())


def test_at_fpe_uses_horizontal_distance_to_the_tracking_point():
    """AtFPE(F): within 3 cm horizontally of the tracking point, whatever the height."""
    raised = make_foot(0.2, 0.07, 0.12, in_contact=False)
    near = np.array([raised.centre[0] + 0.02, raised.centre[1], 0.0])
    far = np.array([raised.centre[0] + 0.05, raised.centre[1], 0.0])
    assert tr.at_fpe(Foot.LEFT, inputs(left=raised, tracking_point=near))
    assert not tr.at_fpe(Foot.LEFT, inputs(left=raised, tracking_point=far))


def test_ground_contact_follows_the_contact_flag():
    """GroundContact(F) is the foot's measured contact."""
    assert tr.ground_contact(Foot.RIGHT, inputs())
    assert not tr.ground_contact(
        Foot.RIGHT, inputs(right=make_foot(0, -0.07, 0.1, in_contact=False))
    )


def test_full_contact_needs_both_feet_loaded_and_flat():
    """FullContact: both flat and loaded; a tilted or unloaded foot breaks it."""
    assert tr.full_contact(inputs())
    assert not tr.full_contact(inputs(left=make_foot(0, 0.07, pitch=0.2)))
    assert not tr.full_contact(inputs(right=make_foot(0, -0.07, force=1.0)))


def test_walking_is_the_commanded_velocity_above_threshold():
    """Walking: |v_cmd| = 0.1 m/s is walking, 0.01 m/s (below 0.02) is not."""
    assert tr.walking(inputs(commanded_velocity=np.array([0.1, 0.0, 0.0])))
    assert not tr.walking(inputs(commanded_velocity=np.array([0.01, 0.0, 0.0])))


def test_step_needed_when_the_reference_leaves_the_support_polygon():
    """A reference outside the double-support polygon needs a step; inside it does not."""
    assert tr.step_needed(inputs(reference_point=np.array([0.3, 0.0, 0.0])))
    assert not tr.step_needed(inputs(reference_point=np.array([0.05, 0.0, 0.0])))
    assert tr.step_needed(inputs(reference_step_needed=True))


def test_a_hovering_foot_counts_for_the_support_polygon_only_while_standing():
    """Standing, a foot unloaded by a push but within hover_height (1 cm) of the ground still
    spans the polygon (S between the feet needs no step); 3 cm up, or walking, it does not."""
    between = np.array([0.02, 0.0, 0.0])
    hovering = make_foot(0.0, -0.07, 0.055, in_contact=False)  # sole 5 mm up
    assert not tr.step_needed(inputs(right=hovering, reference_point=between))
    raised = make_foot(0.0, -0.07, 0.08, in_contact=False)  # 3 cm up
    assert tr.step_needed(inputs(right=raised, reference_point=between))
    walk = np.array([0.1, 0.0, 0.0])
    assert tr.step_needed(inputs(right=hovering, reference_point=between, commanded_velocity=walk))


def test_pushed_away_sends_drop_back_to_swing_only_in_the_air():
    """Failure mode 3: tracking point 20 cm from the airborne foot → back to Swing."""
    raised = make_foot(0.2, 0.07, 0.07, in_contact=False)
    away = raised.centre + np.array([0.20, 0.0, 0.0])
    assert tr.pushed_away(Foot.LEFT, inputs(left=raised, tracking_point=away))
    landed = make_foot(0.2, 0.07)
    assert not tr.pushed_away(Foot.LEFT, inputs(left=landed, tracking_point=away))


def test_retarget_needed_when_the_tracking_point_moves_from_the_planned_target():
    """Failure mode 2: a 3 cm move of the tracking point re-plans the swing; 1 cm does not."""
    planned = np.array([0.2, 0.1, 0.0])
    assert tr.retarget_needed(
        inputs(planned_target=planned, tracking_point=planned + np.array([0.03, 0, 0]))
    )
    assert not tr.retarget_needed(
        inputs(planned_target=planned, tracking_point=planned + np.array([0.01, 0, 0]))
    )
    assert tr.retarget_needed(inputs(planned_target=None))


def test_wrong_foot_when_the_point_is_across_the_stance_foot():
    """Failure mode 2: left foot raised, point 10 cm to the right of the right foot → wrong foot."""
    raised = make_foot(0.0, 0.07, 0.09, in_contact=False)
    across = RIGHT.centre + np.array([0.0, -0.10, 0.0])
    beside = RIGHT.centre + np.array([0.1, 0.14, 0.0])
    assert tr.wrong_foot(Foot.LEFT, inputs(left=raised, tracking_point=across))
    assert not tr.wrong_foot(Foot.LEFT, inputs(left=raised, tracking_point=beside))


def test_signed_distance_is_positive_inside_and_negative_outside():
    """Sole 0.18×0.10 m: its centre is 5 cm inside; 1 cm beyond the toe is −1 cm."""
    assert abs(signed_distance_inside(CENTRE_L, LEFT.corners) - 0.05) < 1e-12
    toe = np.array([0.12, 0.07, 0.0])
    assert abs(signed_distance_inside(toe, LEFT.corners) + 0.01) < 1e-12


def test_parameters_are_frozen_values():
    """TransitionParameters is a frozen value: replace() makes a new one."""
    p = tr.TransitionParameters()
    q = dataclasses.replace(p, cop_margin=0.02)
    assert p.cop_margin == 0.01 and q.cop_margin == 0.02


def test_choose_swing_foot_side_steps_rather_than_crossing():
    """Reference 20 cm right of the right foot: TakeStep says left, choose_swing_foot says right."""
    inp = inputs(reference_point=RIGHT.centre + np.array([0.0, -0.2, 0.0]))
    assert tr.take_step(Foot.LEFT, inp)
    assert tr.choose_swing_foot(inp) is Foot.RIGHT
    ahead = inputs(reference_point=np.array([0.3, -0.02, 0.0]))
    assert tr.choose_swing_foot(ahead) is Foot.LEFT


def test_choose_swing_foot_never_lifts_the_only_foot_on_the_ground():
    """Right foot hanging behind (after a long step), reference behind the left foot: TakeStep
    says left (further away), but the left foot carries the robot alone, so the right steps;
    with both feet down TakeStep's choice stands."""
    front = make_foot(0.22, 0.07)
    hanging = make_foot(-0.04, -0.07, z=0.06, in_contact=False)
    S = np.array([0.06, 0.0, 0.0])
    inp = inputs(left=front, right=hanging, reference_point=S)
    assert tr.take_step(Foot.LEFT, inp)
    assert tr.choose_swing_foot(inp) is Foot.RIGHT
    both = inputs(left=front, right=make_foot(-0.04, -0.07), reference_point=S)
    assert tr.choose_swing_foot(both) is Foot.LEFT
    mirrored = inputs(
        left=make_foot(-0.04, 0.07, z=0.06, in_contact=False),
        right=make_foot(0.22, -0.07),
        reference_point=S,
    )
    assert tr.choose_swing_foot(mirrored) is Foot.LEFT


def test_choose_swing_foot_steps_with_the_loaded_foot_when_the_hovering_one_would_cross():
    """Standing, pushed to the left: the right foot hovers 5 mm up and S is 12 cm left of the
    loaded left foot. The right foot could only cross in front of it, so the loaded left foot
    side-steps (the right one goes down in Push). Raised 3 cm, or walking, the airborne foot
    still steps; with S between the feet the hovering foot steps as before."""
    hovering = make_foot(0.0, -0.07, 0.055, in_contact=False)
    out_left = CENTRE_L + np.array([0.0, 0.12, 0.0])
    assert tr.choose_swing_foot(inputs(right=hovering, reference_point=out_left)) is Foot.LEFT
    mirrored = make_foot(0.0, 0.07, 0.055, in_contact=False)
    out_right = RIGHT.centre + np.array([0.0, -0.12, 0.0])
    assert tr.choose_swing_foot(inputs(left=mirrored, reference_point=out_right)) is Foot.RIGHT
    raised = make_foot(0.0, -0.07, 0.08, in_contact=False)
    assert tr.choose_swing_foot(inputs(right=raised, reference_point=out_left)) is Foot.RIGHT
    walk = np.array([0.1, 0.0, 0.0])
    moving = inputs(
        right=hovering, reference_point=out_left, commanded_velocity=walk, tie_breaker=Foot.RIGHT
    )  # (the left foot landed last: the right one is the trailing foot, not a bounce)
    assert tr.choose_swing_foot(moving) is Foot.RIGHT
    between = inputs(right=hovering, reference_point=np.array([0.02, 0.0, 0.0]))
    assert tr.choose_swing_foot(between) is Foot.RIGHT


def test_walking_a_foot_that_bounced_off_after_landing_is_not_chosen_again():
    """Walking, the front (left) foot landed last and lost contact 5 mm up: it bounced; TakeStep
    picks the rear right foot (further from S ahead) instead of stepping the left one again.
    The same foot 3 cm up, or the trailing foot in the air, or standing: the airborne one."""
    walk = np.array([0.1, 0.0, 0.0])
    right_behind = make_foot(-0.1, -0.07)
    ahead = np.array([0.2, 0.0, 0.0])
    front = make_foot(0.1, 0.07, 0.055, in_contact=False)
    kw = dict(right=right_behind, reference_point=ahead, commanded_velocity=walk)
    bounced = inputs(left=front, tie_breaker=Foot.RIGHT, **kw)  # left landed last
    assert tr.bounced(Foot.LEFT, bounced)
    assert tr.choose_swing_foot(bounced) is Foot.RIGHT
    lifted = inputs(left=make_foot(0.1, 0.07, 0.08, in_contact=False), tie_breaker=Foot.RIGHT, **kw)
    assert tr.choose_swing_foot(lifted) is Foot.LEFT
    trailing = inputs(left=front, tie_breaker=Foot.LEFT, **kw)  # right landed last
    assert tr.choose_swing_foot(trailing) is Foot.LEFT
    standing = inputs(left=front, right=right_behind, reference_point=ahead, tie_breaker=Foot.RIGHT)
    assert tr.choose_swing_foot(standing) is Foot.LEFT
    off = dataclasses.replace(bounced, params=tr.TransitionParameters(walk_bounce_height=0.0))
    assert tr.choose_swing_foot(off) is Foot.LEFT


def test_mean_yaw_takes_the_shorter_arc():
    """Two headings either side of ±π average to π (the arithmetic mean would give 0); near
    0 it is the arithmetic mean; the order does not matter (up to 2π)."""
    assert abs(abs(mean_yaw(3.1, -3.1)) - np.pi) < 1e-12
    assert abs(mean_yaw(0.2, -0.1) - 0.05) < 1e-12
    for a, b in ((3.0, -2.9), (-1.0, 2.5), (0.4, 0.4)):
        d = mean_yaw(a, b) - mean_yaw(b, a)
        assert abs(np.remainder(d + np.pi, 2 * np.pi) - np.pi) < 1e-12
