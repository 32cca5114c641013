"""Transition functions of the gait state machine (thesis section 3.2.1, failure modes 3.3.1).

Each function is pure: it reads one frozen `TransitionInputs` value and returns a bool. The
state machine (`state_machine.py`) builds that value every tick from the measured feet, the
filtered stepping reference (SFPE, 3D FPE or ICP) and its own tracking point.

Thesis functions (section 3.2.1):

- ``take_step(F)``      the reference point is further from foot F than from the other foot.
- ``cop_in_foot(F)``    the COP is at least a margin inside F's sole polygon.
- ``clear_of_ground(F)`` every corner of F's sole is at least a clearance above the ground.
- ``at_fpe(F)``         F is within a horizontal distance of the tracking point.
- ``ground_contact(F)`` F's sole touches the ground.
- ``full_contact()``    both soles are on the ground and flat.
- ``walking()``         a walking velocity is commanded.

Additions for the failure modes of section 3.3.1:

1. Ties in ``take_step``: when both feet are equally far (within ``tie_tolerance``) from the
   reference, the foot named by ``tie_breaker`` steps, so exactly one of take_step(LEFT) and
   take_step(RIGHT) is true and the answer never depends on evaluation order.
2. Pushed during Lift/Swing: ``retarget_needed`` says the tracking point moved far enough from
   the point the swing spline was planned for that it must be re-planned; ``wrong_foot`` says
   the new point is on the far side of the stance foot (reaching it would cross the legs), so
   the raised foot is put down and a new round of recovery starts with the other foot.
3. Pushed away in Drop: ``pushed_away`` leads from Drop back to Swing when the tracking point
   has moved away from the dropping foot before it touched the ground.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from balance_estimators.errors import require_finite_fields
from balance_estimators.gait.feet import Foot, FootState, signed_distance_inside

__all__ = [
    "TransitionInputs",
    "TransitionParameters",
    "at_fpe",
    "choose_swing_foot",
    "clear_of_ground",
    "cop_in_foot",
    "full_contact",
    "ground_contact",
    "horizontal_distance",
    "hovering",
    "lateral_offset",
    "pushed_away",
    "retarget_needed",
    "step_needed",
    "take_step",
    "walking",
    "wrong_foot",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class TransitionParameters:
    """Thresholds of the transition functions (SI units).

    Attributes:
        tie_tolerance: |d_F − d_other| below which take_step is a tie [m].
        cop_margin: how far inside the sole polygon the COP must be for cop_in_foot [m].
        clearance: sole height above ground for clear_of_ground [m].
        at_fpe_distance: horizontal distance to the tracking point for at_fpe [m].
        flat_tilt: largest sole tilt still counted as flat for full_contact [rad].
        min_normal_force: vertical force for a foot to count as loaded in full_contact [N].
        walking_speed: commanded speed above which walking() is true [m/s].
        retarget_distance: tracking-point move that re-plans the swing spline [m].
        pushed_away_distance: horizontal foot-to-tracking-point distance in Drop that sends the
            machine back to Swing [m] (must exceed at_fpe_distance).
        min_step_width: smallest lateral distance of a swing target from the stance foot,
            towards the swing side, in the stance foot frame [m].
        crossing_margin: how far past the stance foot's centre line (to the far side) the
            tracking point must be before wrong_foot fires [m].
        ground_height: height of the (flat) ground [m].
        step_margin: how far outside the support polygon S must be for step_needed [m].
        hover_height: standing (not walking), a foot out of contact at most this high above
            the ground still counts for step_needed's support polygon [m]. A push that tips
            the biped unloads the far foot at once; stepping with that foot was then forced
            (it is the one in the air) although leaning would have caught the push — with the
            momentum QP, 45° pushes of 14 N·s fell with a step and survived without one.
            Standing full grid (16 directions × 8–16 N·s): 120 → 132 of 144 survived with
            0.01 m (130 with 0.005); while walking it cost the sweep 6.4 → 4.8 s, so it is
            off there for the polygon. Walking, it is used for one thing: a dropping foot
            this close counts as landed after ``GaitParameters.walk_hover_landing``.
        walk_bounce_height: walking, a foot that landed last and is out of contact at most
            this high above the ground has bounced off; it is not chosen to step again just
            because it is the one in the air (TakeStep decides) [m] (0 = off). At 0.33–0.35
            m/s the front foot lost contact 0.2 s after touchdown, stepped again, and the rear
            foot was left a 0.48 m catch at 0.65 m/s (fell at 9–14 s).
    """

    tie_tolerance: float = 0.005
    cop_margin: float = 0.01
    clearance: float = 0.02
    at_fpe_distance: float = 0.03
    flat_tilt: float = 0.05
    min_normal_force: float = 5.0
    walking_speed: float = 0.02
    retarget_distance: float = 0.02
    pushed_away_distance: float = 0.15
    min_step_width: float = 0.12
    crossing_margin: float = 0.02
    ground_height: float = 0.0
    step_margin: float = 0.01
    hover_height: float = 0.01
    walk_bounce_height: float = 0.01

    def __post_init__(self) -> None:
        require_finite_fields(self)


@dataclass(frozen=True)
class TransitionInputs:
    """Everything the transition functions read, at one tick (world frame, SI units).

    Attributes:
        left, right: measured soles.
        reference_point: filtered stepping reference S (SFPE, 3D FPE or ICP) [m].
        reference_step_needed: the estimator's own step_needed flag for that point.
        tracking_point: where the swing foot is sent (offset from the reference) [m].
        cop: overall centre of pressure [m], or None when no foot touches the ground.
        commanded_velocity: commanded walking velocity of the COM [m/s].
        tie_breaker: the foot that steps when both are equally far from the reference.
        planned_target: the tracking point the current swing spline was planned for, or None.
        params: thresholds.
    """

    left: FootState
    right: FootState
    reference_point: FloatArray
    reference_step_needed: bool
    tracking_point: FloatArray
    cop: FloatArray | None
    commanded_velocity: FloatArray
    tie_breaker: Foot = Foot.LEFT
    planned_target: FloatArray | None = None
    params: TransitionParameters = field(default_factory=TransitionParameters)

    def foot(self, foot: Foot) -> FootState:
        """The measured state of `foot` (LEFT or RIGHT)."""
        if foot is Foot.LEFT:
            return self.left
        if foot is Foot.RIGHT:
            return self.right
        raise ValueError(f"expected Foot.LEFT or Foot.RIGHT, got {foot!r}")


def horizontal_distance(a: FloatArray, b: FloatArray) -> float:
    """Distance between two points projected on the ground plane [m]."""
    return float(np.hypot(a[0] - b[0], a[1] - b[1]))


def take_step(foot: Foot, inp: TransitionInputs) -> bool:
    """TakeStep(F): the reference point is further from foot F than from the other foot.

    Distances are horizontal, from the sole centres. A tie (|d_F − d_other| ≤ tie_tolerance)
    goes to ``inp.tie_breaker`` (failure mode 1 of section 3.3.1), so exactly one foot is
    chosen whatever the order of evaluation.
    """
    d_f = horizontal_distance(inp.reference_point, inp.foot(foot).centre)
    d_o = horizontal_distance(inp.reference_point, inp.foot(foot.other).centre)
    if abs(d_f - d_o) <= inp.params.tie_tolerance:
        return foot is inp.tie_breaker
    return d_f > d_o


def choose_swing_foot(inp: TransitionInputs) -> Foot:
    """The foot to step with: TakeStep's choice, unless that step would cross the legs, and
    never the only foot on the ground.

    TakeStep (section 3.2.1) picks the foot further from the reference. For a sideways push
    that is the foot on the far side, which would have to cross in front of the stance foot
    (the situation of failure mode 2); when the reference lies past the other foot's centre
    line (`wrong_foot`), the near foot side-steps instead. This keeps a new round of recovery
    after a wrong-foot put-down from choosing the same foot again.

    When only one foot is in contact the other one steps, wherever the reference is: after a
    long recovery step the trailing leg cannot reach the ground, and TakeStep then picked the
    loaded front foot, whose lift timed out while the robot sank (9 N·s from behind fell so).
    Measured on the standing push grid (16 directions × 8–16 N·s, 144 runs): 90 → 99
    survived, 76 → 80 ending at rest; walking sweep 4.7 → 4.9 s. Not, walking, when the
    foot in the air is the one that landed last and has only bounced off (`bounced`).

    Except, standing, when the other foot only hovers (within ``hover_height``) and S is
    across the loaded foot (`wrong_foot`): a sideways push has tipped the robot onto the
    loaded foot's outer edge, the near foot cannot step across it, and choosing it put it
    down (wrong foot) round after round while the COM drifted out (15 N·s at 90°: fell after
    two such rounds). The loaded foot steps instead: Push puts the hovering foot down and
    moves the COP into it, then the loaded foot side-steps. Standing SFPE grid (16
    directions × 8–16 N·s): 133 → 140 of 144; 15 N·s at 90° and 270° survived with one
    side-step. Not while walking: the mid-swing grid (ICP walker) lost 2 of 64 cells.
    """
    probe = dataclasses.replace(inp, tracking_point=inp.reference_point)
    if inp.left.in_contact != inp.right.in_contact:
        airborne = Foot.RIGHT if inp.left.in_contact else Foot.LEFT
        if hovering(airborne, inp) and wrong_foot(airborne, probe):
            return airborne.other
        if not bounced(airborne, inp):
            return airborne
    first = Foot.LEFT if take_step(Foot.LEFT, inp) else Foot.RIGHT
    if wrong_foot(first, probe):
        return first.other
    return first


def bounced(foot: Foot, inp: TransitionInputs) -> bool:
    """Walking, `foot` landed last (the tie-breaker is the other foot) and is out of contact
    but within ``walk_bounce_height`` of the ground: it bounced off, it was not lifted."""
    f = inp.foot(foot)
    return (
        inp.params.walk_bounce_height > 0.0
        and walking(inp)
        and not f.in_contact
        and foot is inp.tie_breaker.other
        and f.clearance(inp.params.ground_height) <= inp.params.walk_bounce_height
    )


def hovering(foot: Foot, inp: TransitionInputs) -> bool:
    """Standing (not walking), `foot` is out of contact but its lowest sole corner is within
    ``hover_height`` of the ground: unloaded by a push, not lifted."""
    f = inp.foot(foot)
    return (
        not f.in_contact
        and not walking(inp)
        and f.clearance(inp.params.ground_height) <= inp.params.hover_height
    )


def step_needed(inp: TransitionInputs) -> bool:
    """A recovery step is needed: the estimator says so, or S is outside the support polygon.

    "Outside" means more than ``step_margin`` beyond the convex hull of the corners of the
    feet in contact (a point on the edge, where the SFPE sits when the COM just comes to rest
    over the anchor, is not a step) — standing, also of a foot hovering at most
    ``hover_height`` above the ground; without any contact a step is always needed.
    """
    if inp.reference_step_needed:
        return True
    if not (inp.left.in_contact or inp.right.in_contact):
        return True
    corners = [
        inp.foot(f).corners
        for f in (Foot.LEFT, Foot.RIGHT)
        if inp.foot(f).in_contact or hovering(f, inp)
    ]
    margin = inp.params.step_margin
    return signed_distance_inside(inp.reference_point, np.vstack(corners)) < -margin


def cop_in_foot(foot: Foot, inp: TransitionInputs) -> bool:
    """COPInFoot(F): the COP is at least ``cop_margin`` inside F's sole polygon."""
    if inp.cop is None or not np.all(np.isfinite(inp.cop)):
        return False
    return signed_distance_inside(inp.cop, inp.foot(foot).corners) >= inp.params.cop_margin


def clear_of_ground(foot: Foot, inp: TransitionInputs, clearance: float | None = None) -> bool:
    """ClearOfGround(F): F is out of contact and its lowest sole corner is ≥ `clearance` up
    (default the ``clearance`` threshold)."""
    f = inp.foot(foot)
    h = inp.params.clearance if clearance is None else clearance
    return (not f.in_contact) and f.clearance(inp.params.ground_height) >= h


def at_fpe(foot: Foot, inp: TransitionInputs) -> bool:
    """AtFPE(F): F's sole centre is within ``at_fpe_distance`` of the tracking point."""
    return (
        horizontal_distance(inp.foot(foot).centre, inp.tracking_point) <= inp.params.at_fpe_distance
    )


def ground_contact(foot: Foot, inp: TransitionInputs) -> bool:
    """GroundContact(F): F's sole touches the ground."""
    return inp.foot(foot).in_contact


def full_contact(inp: TransitionInputs) -> bool:
    """FullContact: both soles in contact, loaded with ≥ min_normal_force and flat."""
    p = inp.params
    return all(
        f.in_contact and f.normal_force >= p.min_normal_force and f.tilt <= p.flat_tilt
        for f in (inp.left, inp.right)
    )


def walking(inp: TransitionInputs) -> bool:
    """Walking: the commanded walking velocity exceeds ``walking_speed`` (horizontal norm)."""
    v = inp.commanded_velocity
    return float(np.hypot(v[0], v[1])) > inp.params.walking_speed


def pushed_away(foot: Foot, inp: TransitionInputs) -> bool:
    """Drop → Swing (failure mode 3): the tracking point moved away from the dropping foot.

    True when F is still in the air and its horizontal distance to the tracking point exceeds
    ``pushed_away_distance``.
    """
    if inp.foot(foot).in_contact:
        return False
    d = horizontal_distance(inp.foot(foot).centre, inp.tracking_point)
    return d > inp.params.pushed_away_distance


def retarget_needed(inp: TransitionInputs) -> bool:
    """Lift/Swing re-targeting (failure mode 2): the tracking point left the planned target.

    True when no spline was planned yet or the tracking point moved more than
    ``retarget_distance`` from the point the swing spline aims at.
    """
    if inp.planned_target is None:
        return True
    return (
        horizontal_distance(inp.planned_target, inp.tracking_point) > inp.params.retarget_distance
    )


def lateral_offset(foot: Foot, inp: TransitionInputs) -> float:
    """Signed lateral distance [m] of the tracking point from the stance foot (the other one).

    Measured along the stance foot's y axis, positive towards the swing foot's side (left for
    the left foot), so a target that needs crossed legs is negative.
    """
    stance = inp.foot(foot.other)
    y_axis = stance.rotation[:, 1]
    lateral = float(np.dot(inp.tracking_point[:2] - stance.centre[:2], y_axis[:2]))
    return lateral if foot is Foot.LEFT else -lateral


def wrong_foot(foot: Foot, inp: TransitionInputs) -> bool:
    """Failure mode 2: the tracking point is across the stance foot from the raised foot F.

    True when the lateral offset (see `lateral_offset`) is below −crossing_margin: the point
    is past the stance foot's centre line on the far side, so the raised foot cannot reach it
    without crossing the legs; it is put down and the other foot takes the next step.
    """
    return lateral_offset(foot, inp) < -inp.params.crossing_margin
