"""The symmetric fall–catch–repeat gait state machine (thesis chapter 3, section 4.3).

States (section 3.2.1): Stand, Lean, F Push, F Lift, F Swing, F Drop, Settle, F ∈ {left,
right}. Each tick `GaitStateMachine.update` takes the measured feet, COM and balance-point
estimates and returns a frozen `GaitTargets`: COM position/velocity and both foot poses, from
quintic splines (`spline.py`), plus the filtered stepping reference and the tracking point.

Leaning (Fig. 4.6b, section 4.3): the desired COM velocity is

    v̄_C = K · (S̄ − S) + v_cmd,                                                   (L)

with S the low-pass filtered stepping reference (SFPE by default, or 3D FPE / ICP), S̄ its
desired position and K = 5 s⁻¹. S̄ is the support centre in Stand and Settle, moves with
v_cmd in Lean, is the stance-foot centre in Push (which shifts the COP into the stance foot
"by augmenting the desired COM velocity", section 3.2.1) and the centre of the coming double
support (midway between the stance foot and the tracking point) in Lift/Swing/Drop. The COM
position target integrates v̄_C and is kept within ``max_com_lead`` of the measured COM; the default
0 makes it a pure velocity reference (target = measured COM, feed-forward v̄_C), as the
momentum reference of Fig. 4.6b: an integrated position target adds a lagged integrator to
the loop and made quiet standing oscillate with growing amplitude in MuJoCo. While a step is
under way (Push to Drop) the bound is ``step_com_lead`` (0.04 m): there the position error
adds the push the servo-tracked COM lacks (standing push grid, 8 directions × 8–16 N·s:
20/40 survived with 0, 24–28/40 with 0.03–0.06 m; walking sweep unchanged).

Walking: S̄ starts at S on entering Lean and moves with v_cmd (at most ``max_walk_lead`` ahead
of S); across the walking direction it goes to the stance foot in Push, to the coming support
centre in single support. The robot leans until it falls (S leaves the support polygon) and
then steps — "fall, catch, repeat" (chapter 3) — except that the first step from rest starts
once S is ``walk_start_lead`` ahead of the support centre, and after it the rear foot steps
as soon as Settle ends (``continuous_walking``). From a staggered stance (one foot well ahead
after a recovery step) Push first brings S onto the front stance foot along v_cmd as well
(``walk_transfer_distance``), so the rear foot does not lift with the COM far behind it.

Stepping (section 3.2.1): a step starts when the filtered S has been more than
``step_margin`` outside the support polygon for ``step_confirm_time`` (optionally also when
the estimator's own unfiltered step_needed flag is raised, ``use_step_flag``). The swing foot
is TakeStep's choice (the foot further from S), except that a step which would cross the legs
is taken by the near foot instead (`transitions.choose_swing_foot`). The tracking point is S
offset by ``walk_offset`` behind it (along v_cmd) when walking and by ``recover_offset`` in
front of it (along the fall direction) when recovering or stopping; it is clamped to a
reachable region around the stance foot (``min_step_width``, ``max_step_length``).

Failure-mode handling (section 3.3.1): (1) deterministic ties (the tie-breaker alternates
after each step); (2) pushed in Lift/Swing: the swing spline is re-planned whenever the
tracking point moves by ``retarget_distance``, a point across the stance foot puts the raised
foot down (``wrong_foot``), and a swing foot that touches the ground lands (Settle) so a new
round starts; (3) Drop → Swing when the tracking point moved ``pushed_away_distance`` away
(walking, optionally also once per step when it moved ``walk_pushed_out_distance`` outward,
and once per step when the push observer (`push_observer.PushObserver`) sees a push towards
the swing foot's side above ``walk_push_accel``, which also keeps a walking swing from
dropping while it lasts, and a re-swung one ``walk_push_hold`` longer). Additions: a walking
foot put down beside a leaning robot that hovers within ``hover_height`` counts as landed
after ``walk_hover_landing``; Push times out after ``push_timeout`` (the COP need not reach
the stance foot when the robot is already falling), Settle ends early when a new step is
needed.

Realigning (an addition): a recovery step leaves the feet staggered or wide. Standing at rest
for ``realign_delay`` with one foot more than ``realign_distance`` off the stance measured at
reset, the machine takes a voluntary step: Push moves S onto the stance foot (the rear foot
of a staggered stance, else the foot nearer S), then the other foot goes to its reset
placement beside it while S̄ stays on the stance foot. A step needed on the way makes it an
ordinary recovery step. Realigning steps are counted apart (``realign_steps``), not in
``steps_taken``.

If no valid estimate arrived for longer than ``estimate_timeout`` the machine holds Stand
(feet put down where they are, COM over the support centre) and reports it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.dcm import dcm_time_constant
from balance_estimators.errors import ConfigError, require_finite_fields
from balance_estimators.gait import transitions as tr
from balance_estimators.gait.feet import Foot, FootState, mean_yaw
from balance_estimators.gait.push_observer import PushObserver
from balance_estimators.gait.spline import PoseSample, PoseSpline
from balance_estimators.gait.targets import GaitState, GaitTargets

__all__ = [
    "REFERENCES",
    "FootGeometry",
    "GaitInputs",
    "GaitParameters",
    "GaitStateMachine",
    "ReferenceSample",
    "landing_distances",
]

FloatArray = NDArray[np.float64]

REFERENCES = ("sfpe", "fpe3d", "icp")
WALK_REFERENCES = (*REFERENCES, "same")
STEPPING = (GaitState.PUSH, GaitState.LIFT, GaitState.SWING, GaitState.DROP)
TIME_TOLERANCE = 1e-6
"""[s] added to the time spent in a state before it is compared with a duration: in-process
the time is MuJoCo's sum of 1 ms steps, over ROS an exact nanosecond stamp, so the same tick
can be 1e-13 s short of a duration in one and not the other; without it a 0.05 s push timeout
fired one control tick later over ROS than in-process (and the runs parted from there)."""


class ReferenceSample(NamedTuple):
    """One balance-point estimate as the state machine uses it (world frame, m)."""

    point: FloatArray
    valid: bool
    step_needed: bool


@dataclass(frozen=True)
class FootGeometry:
    """Sole geometry in the foot body frame: the (4, 3) contact corners [m]."""

    corners_local: FloatArray

    @property
    def centre_local(self) -> FloatArray:
        """Sole centre in the foot frame [m] (mean of the corners)."""
        return np.asarray(self.corners_local.mean(axis=0), dtype=float)

    def body_position_for(self, sole_centre: ArrayLike, rotation: ArrayLike) -> FloatArray:
        """Foot body origin [m] that puts the sole centre at `sole_centre` with `rotation`."""
        return np.asarray(sole_centre, dtype=float) - np.asarray(rotation) @ self.centre_local


@dataclass(frozen=True)
class GaitInputs:
    """Measurements for one tick (world frame, SI units).

    Attributes:
        time: [s].
        com, com_velocity: measured COM [m] and its velocity [m/s].
        left, right: measured soles.
        cop: overall centre of pressure [m] or None.
        estimates: balance points by name ("sfpe", "fpe3d", "icp", …); a missing or invalid
            entry counts as no estimate this tick.
        walking_estimates: the same points with the estimator's walking swing-leg model
            (``/balance/estimate_walking``, config/estimator.yaml
            ``momentum.walking_swing_leg``), used instead of ``estimates`` while walking is
            commanded straight, forward or backward (the sideways command |vy| at most
            ``transitions.walking_speed``: walking sideways or diagonally, the lifted leg's
            sideways swing is the walk's own); None (the default): ``estimates`` serve
            throughout.
        cmd_vel: commanded walking velocity (vx, vy) [m/s] or (vx, vy, wz) [m/s, rad/s]: the
            COM velocity in the walking heading frame (the feet's mean heading at reset,
            turned by the yaw rate commanded since while walking; for a robot that starts
            facing +x it is the world frame until it turns) and the yaw rate of that heading.
        specific_angular_momentum: the measured centroidal angular momentum per unit mass
            k_G / m [m²/s] (world frame), for the push observer's full centroidal form
            (`push_observer`); None: its LIPM form.
    """

    time: float
    com: FloatArray
    com_velocity: FloatArray
    left: FootState
    right: FootState
    cop: FloatArray | None
    estimates: Mapping[str, ReferenceSample]
    cmd_vel: FloatArray = field(default_factory=lambda: np.zeros(3))
    walking_estimates: Mapping[str, ReferenceSample] | None = None
    specific_angular_momentum: FloatArray | None = None

    def foot(self, foot: Foot) -> FootState:
        """The measured state of `foot` (LEFT or RIGHT)."""
        if foot is Foot.LEFT:
            return self.left
        if foot is Foot.RIGHT:
            return self.right
        raise ValueError(f"expected Foot.LEFT or Foot.RIGHT, got {foot!r}")


@dataclass(frozen=True)
class GaitParameters:
    """Parameters of the gait controller (defaults in config/gait.yaml), SI units.

    Attributes:
        reference: stepping reference, one of REFERENCES.
        walk_reference: the reference while walking is commanded, one of REFERENCES or
            "same" (= ``reference``). Default ``icp``: the QP holds the COM height, so the
            COM moves as the ICP's linear inverted pendulum assumes, while the SFPE's
            rigid-leg pendulum must climb over the front foot: in double support at
            0.38 m/s it put S 1 cm ahead of the COM (ICP 7.5 cm) — the walker sped up with
            S saying "no step needed" — and jumped 0.01 ↔ 0.12 m between ticks in single
            support (walking sweeps, 3 shifted speed grids: 8.3 s mean time to fall with
            the SFPE, 9.5 s with the ICP). Push recovery from standing keeps ``reference``.
        stepping_enabled: False = leaning only (never leaves Stand/Lean).
        lean_gain: K of eq. (L) [1/s] (thesis: 5).
        single_support_gain: K used in Push…Drop [1/s].
        max_com_speed: bound on |v̄_C| [m/s].
        max_com_lead: bound on |c_target − c_measured| horizontally [m].
        step_com_lead: the same bound from Push to Drop (a step under way) [m]: there the
            COM target integrates v̄_C up to this far from the measured COM, so a COM that
            lags its velocity reference is pulled on by a position error too.
        walk_step_com_lead: ``step_com_lead`` while walking is commanded [m]. With the
            momentum QP the COM follows its target closely, and a lead that helps a recovery
            step accelerates every walking step (walking sweep, QP: 3.3 s mean time to fall
            with 0.04, 4.2 s with 0; standing full grid 120 → 110/144 with 0 for both).
        max_walk_lead: bound on |S̄ − S| while walking [m] (S̄ waits for a slow robot).
        max_walk_acceleration: the walking velocity that moves S̄ and feeds eq. (L) forward
            follows cmd_vel at most this fast [m/s²] (0 = at once). Started at full speed,
            the first step from rest was a long lunge (0.28 m at 0.3 m/s), the COM sank 5 cm
            and the stretched rear leg could not lift (walking sweep, 3 shifted speed grids:
            mean time to fall 7.3 → 8.3 s with 0.1 m/s²).
        continuous_walking: while walking, after the first step the rear foot steps as soon
            as Settle ends (instead of waiting for S to leave the support polygon).
        max_lateral_walk_speed: the part of cmd_vel across the walking heading (its y) is
            clipped to this [m/s] (status "lateral cmd_vel clipped"; 0 = no sideways
            walking). Walking sideways (session 14) the feet alternate, the lead foot first
            (the one on the side of the motion), the trailing foot comes in to the reset
            stance width and the lead foot goes out to it plus a stride (see
            ``walk_lateral_stride_time``); the weight moves across as in forward walking (S̄
            onto the stance foot in Push, between the feet in single support). 20 s walks:
            0.03–0.2 m/s straight sideways and 20 diagonal commands with |vx| ≤ 0.12 m/s
            and |vy| ≤ 0.15 m/s walked; before it 0.1 m/s sideways fell after 3–5 steps
            (the rear foot along v_cmd always stepped, in, and could not pass the other).
        lateral_walk_forward_limit: the lateral limit shrinks with the forward command:
            full up to half this forward speed, linearly to none at it [m/s] (0 = no
            taper). Measured 20 s walks with the sideways gait: at 0.15 m/s forward 0.03 and
            0.05 sideways walked, 0.1 fell; at 0.2–0.3 forward all of 0.02–0.1 fell.
        walk_lateral_stride_time: the stride period [s] before a sideways walk has taken two
            steps (then the time of the last two); measured 0.7 s.
        walk_lateral_max_lag: the commanded lateral position, which adds the COM's lag
            behind it to the lead foot's stride, stays this close to the COM [m]. With
            0.08 the first strides of a diagonal walk went 0.3 m wide and the robot fell
            (before the stride used the ramped speed); with 0.05 diagonals came closer to
            their lateral command ((0.1, 0.1) m/s: 0.087 instead of 0.075 m/s; 18 of 18 20 s
            walks) but a forward walk started 3 s after a sideways stop fell in 2 of 4 cases
            (0.03: 0 of 4), and with 0.08 (0.18, 0.06) fell at 14.9 s.
        max_turn_rate: cmd_vel's yaw rate is clipped to this [rad/s] (0 = no turning). While
            walking, the walking heading (the frame of cmd_vel) turns at that rate and each
            swing foot lands with it, so the walk turns a step at a time. A yaw rate without
            a walking speed turns on the spot (``turn_step_angle``).
        turn_forward_limit: the yaw rate limit shrinks with the forward command: the full
            ``max_turn_rate`` up to half this forward speed, linearly to none at it [m/s] (0 =
            no taper). Turning while walking fast fell (20 s walks from 0.5 s: at 0.3 rad/s
            0.22, 0.25 and 0.3 m/s fell, 0.1–0.2 walked; at 0.25 rad/s 0.3 and 0.35 fell; at
            0.2 rad/s 0.3 and 0.35; at 0.15 and 0.1 rad/s 0.35 fell, 0.3 walked).
        turn_step_angle: turning on the spot (session 14): the heading turns at the yaw rate
            but at most this far ahead of the feet's mean yaw [rad] (0 = no turning on the
            spot), and while a foot is more than ``turn_tolerance`` off it the robot, at rest
            in Stand, takes turn steps: a realigning step (the weight onto the stance foot,
            S̄ held where S got ``realign_transfer_margin`` inside its sole, lift once the
            COP is in it and the COM at rest) that puts the foot further off the heading
            at its place in the reset stance turned to the heading about the support centre
            where the turn started, with the heading's yaw. About 1.1 s per step, so the turn
            reaches ≈ 0.17 rad/s however fast it is asked (20 s at 0.2 and ±0.3 rad/s: 3.2 rad
            turned, the COM within 4 cm of where it started; 0.05 rad/s: 0.93 of 0.98 rad;
            0.5 rad fell at 3 s).
        turn_tolerance: a foot this close to the heading's yaw needs no turn step [rad]; the
            turn ends when both are.
        walk_start_lead: walking from rest (no step taken yet), the first step starts when S
            is this far ahead of the support centre along v_cmd [m] (TakeStep's foot; 0 =
            when S leaves the support polygon, the thesis's lean-until-falling). Leaning until
            S left the 0.2 m long polygon took 1.5 s at 0.1 m/s and made the first step a
            lunge (the COM at 0.33 m/s in its swing, 0.15 m/s in steady walking), and a push in
            that step fell from 4–6 N·s sideways. Mid-swing grids at 0.1 m/s, ICP / SFPE walker
            cells of 64 on the two impulse grids: with 0.07 (the COM at most 0.19 m/s) first
            step 53 / 52 and 53 / 47 (was 50 / 48 and 47 / 46), steady walking (pushed after
            3 s) 58 / 54 and 52 / 50 (was 56 / 53 and 54 / 50); with 0.05 first step 56 / 56
            and 52 / 50 but steady 53 / 51 and 50 / 45. It cost 20 s walks at 0.27–0.355 m/s
            (36 → 33 of 36: a foot that bounced off stepped again) until
            ``walk_bounce_height`` (36 of 36); 10 s sweeps 57 of 57.
        max_height_lead: bound on |c_target,z − c_z| [m]: after a long step the COM sits
            low; returning to the Stand height is rate-limited so the stance leg never
            extends fast enough to hop off the ground.
        single_support_height_lead: the same bound upwards in Lift/Swing/Drop [m] (0: the
            COM may only hold or sink on one leg).
        com_height: Stand COM height [m]; 0 = the height measured at reset.
        filter_time_constant: first-order low-pass on S [s].
        walk_filter_time_constant: the same while walking is commanded [s]: a walking S
            swings with every step, and reacting to each swing at 0.02 s made the gait
            fragile (walking sweep, 3 shifted speed grids: mean time to fall 4.3 → 5.1 s at
            0.06 s with the IK; with the momentum QP 6.5 s at 0.06, 6.5 at 0.02, 7.3 at
            0.04); standing push recovery wants the short one (full grid 99 → 87/144).
            Session 13, with the ICP walking reference: 0.04 → 0.02 s; the lag of the
            filtered point during a mid-swing push put the foot down on a stale point (a
            sideways push in the left swing: landed at y 0.045 with the ICP heading for
            0.1). Three mid-swing grids, both walkers: 325 → 332 of 384 (no walker-grid
            worse, 5 of 6 better); 20 s walks 18 / 18, 10 s sweeps 57 / 57 kept. Without
            a filter (0): first-step grid 110 against 104, but 20 s walks 13 / 18.
        median_window: samples of the running median applied before the low-pass (1 = off).
            Against the SFPE's swing-leg oscillations while walking (thesis Fig. 3.7) 5 and
            7 samples were tried: three mid-swing grids, both walkers, 325 → 321 and 315 of
            384 survived (the SFPE walker's first step 52 → 55 and 54 of 64, steady grids
            worse), so it stays off.
        estimate_timeout: hold Stand after this long without a valid estimate [s].
        walk_offset: tracking point behind S when walking [m].
        walk_lateral_lookahead: while walking, from Push to Drop the tracking point's offset
            across the walking direction from the stance foot is that of S grown by the
            linear inverted pendulum over this time [s]: d·e^{T/b}, b = sqrt(z_c/g) (eq. of
            the ICP's divergence, thesis ch. 2). The Drop target is fixed when the foot
            reaches the point, but S keeps moving outward until touchdown: at 0.30 m/s the
            foot landed 3 cm inside S and the walker fell sideways at 11 s. 0.05 s: 20 s walks
            at 0.27–0.355 m/s 14 → 18 of 18 (0 = off; with the SFPE as walking reference the
            same idea cost 0.7–1.0 s on the 10 s sweeps). Session 13: 0.05 → 0.08 s, three
            mid-swing grids 332 → 343 of 384 (ICP walker 165 → 176, SFPE walker 167 → 167);
            20 s walks 18 / 18 and 10 s sweeps 57 / 57 kept.
        walk_transfer_distance: walking from a staggered stance (a recovery step left one
            foot ahead): while in Push the stance foot's centre is more than this far ahead of
            S along v_cmd [m], S̄ is the stance-foot centre in both directions and Push waits
            for S to come within this distance (``push_timeout`` does not end it, and the
            swing foot is not re-chosen: with S midway TakeStep would pick the front foot), so the COM
            is over the front foot before the rear one lifts. Without it the rear foot lifted
            with the COM 17 cm behind the front foot and the robot fell back within 1 s;
            walking at 0.15/0.25/−0.1 m/s after a step from 6 pushes (0°/180° 12 N·s, 0°
            15 N·s, 45°, 90°, −135°): 11/18 → 18/18 walk 7 s (0.05 m: 18/18, but one of 5
            walks at 0.1–0.3 m/s after a 15 N·s step fell; 0.12 m: the rear foot landed
            beside the front one with the COM behind both; 0 = off). Only while S is between
            the feet (inside the hull of both soles): pushed backwards mid-swing, the front
            foot stepping back saw the rear stance foot 0.1 m ahead of S and Push waited up to
            the timeout while the robot fell (mid-swing grids, 12 and 13 N·s from the front:
            fell → survived, no other cell changed; the 18 runs above still 18/18).
        walk_transfer_timeout: the longest such Push [s] (0.5 s: 17/18 of the runs above).
        walk_keep_heading: while walking, a swing foot lands with the heading the feet had at
            reset (their mean yaw) instead of the stance foot's measured heading. Copying the
            stance foot let yaw slip accumulate step after step (at 0.1 m/s with the SFPE as
            walking reference both feet had turned 3–8° clockwise after 2.5 s), which swung
            the rear inner sole corners into each other; since the legs collide that tripped
            the SFPE walker (steady mid-swing grids A / B, SFPE walker 39 / 40 → 53 / 50 of
            64, ICP walker 55 / 53 → 56 / 54; 20 s walks at 0.27–0.355 m/s still 18 / 18).
        recover_offset: tracking point in front of S when recovering/stopping [m].
        max_step_length: largest horizontal stance-to-swing-target distance [m].
        walk_stagger_length, walk_staggered_step_width: walking, a swing target at least
            walk_stagger_length ahead of or behind the stance foot's centre (along that foot;
            the soles are 0.18 m long) needs only walk_staggered_step_width to the swing side
            of it instead of the transitions' min_step_width [m]. A push towards the stance
            side in a swing (315° in the first left swing of a walk: S 2 cm inside the right
            foot when the left one dropped) put the swing foot at the walking width, 12 cm
            from the stance foot and 10 cm beside S; the stance foot, 22 cm behind, then
            needed 0.46 s to step out and S was 13 cm past it. Ahead of the stance foot the
            swing foot can land under S and catch it (the soles cannot touch; the 0.35 rad
            hip adduction reaches it). 0.19 m / 0.04 m: mid-swing grids (first step / steady
            A / steady B, ICP + SFPE walker) 57 + 54 / 62 + 62 / 61 + 60 → 59 + 54 / 62 + 62 /
            61 + 61, 356 → 359 of 384; the 10.5 N·s target cells 37 → 40 of 48 (0.21 m: 38;
            only while S is over the stance sole's width: 38). It also narrows the first step
            after a push from behind (the left foot 1.6 cm nearer the right one): the SFPE
            walker's first step fell at 4 N·s from behind (54 of 64 either way; largest before
            the first fall 12/4/4/12/12/10/6/6 → 3/4/4/12/12/10/8/6 N·s, 0° to 315°).
        lift_height: swing sole clearance target [m].
        lift_min_clearance: Lift also ends (→ Swing) once the lift spline has run its
            ``lift_duration`` with the foot off the ground and its lowest corner at least
            this high [m]. The stretched rear leg after a long walking step could raise the
            sole only 1.9 cm of the 2 cm ClearOfGround asks, and Lift ran to its 0.3 s
            timeout while the COM sank; swinging forward brings the foot under the hip, where
            it rises (walking sweeps, 3 shifted speed grids: 8.3 → 8.7 s with the SFPE,
            9.5 → 9.9 s with the ICP; 0.01 m: 8.7 s).
        walk_lifted_shortcut: while walking, a foot that is already off the ground (lowest
            corner ≥ lift_min_clearance up) when its Push starts goes straight to Swing. In
            steady walking the stretched rear leg comes off the ground in Settle, about 0.15 s
            before Lift would raise it; pushed late in a swing, the foot that had to catch the
            push next waited through Settle, Lean, Push and Lift while the COM ran on.
            Together with a Settle that ended at once when a foot was up and a step was
            needed (now part of walk_quick_settle): the 10.5 N·s target cells pushed 0.03 /
            0.06 s after the Swing entry 33 / 33 → 40 / 36 of 48 (at the entry 43 → 43);
            mid-swing grids (first step / steady A / steady B) ICP walker 60 + 61 + 61 →
            62 + 63 + 64, SFPE walker 55 + 62 + 61 → 57 + 58 + 58 (the Push part alone: 351
            of 384); 20 s walks 18 / 18, 10 s sweeps 57 / 57, turning walks 14 / 14,
            sideways grids 64 / 64.
        walk_quick_settle: while walking, Settle ends as soon as a step is needed, without
            waiting for settle_duration. Pushed mid-swing, the swing foot lands with S already
            outside the new support (first walking step, 10.5 N·s at 45°: the catch clamped at
            max_step_length, the sole loaded on its front-outer corner) and the next catch
            waited 0.07 s more in Settle (the right foot stepped in under the COM, then the
            left one stepped out 0.07 s later and the robot fell; now 5 ms later, and it
            walks on). The 10.5 N·s target cells 44 → 46 of 48 (ICP walker 24 of 24; pushed
            0.03 / 0.06 s late 39 / 37 → 38 / 38); mid-swing grids 363 → 363; 20 s walks
            18 / 18, 10 s sweeps 57 / 57, turning walks 14 / 14.
        walk_keep_push_foot: while walking after the first step, Push keeps the foot it
            started with instead of re-choosing it with TakeStep on every tick (Lift and Swing
            still put a wrong foot down). After a push the stepping foot's contact flickers
            and S lies between the feet; TakeStep's choice then flipped the Push foot four
            times in 30 ms (10.5 N·s from the front in a steady left swing, ICP walker: fell)
            and each flip restarted Push. The 10.5 N·s target cells 43 → 44 of 48 (pushed
            0.06 s late 36 → 37); mid-swing grids 362 → 363 of 384.
        walk_pushed_out_distance: while walking, Drop → Swing (failure mode 3) also when the
            tracking point has moved more than this far outward from the Drop target, across
            the heading (away from the stance foot), at most once per step [m] (0 = off, the
            default). A push that comes as a walking foot drops moves the point sideways by
            less than ``pushed_away_distance`` before touchdown: 10.5 N·s from the right
            0.03 s into a steady right swing (ICP walker), the foot landed at y −0.083 with
            the point at −0.148, S ran past the sole's outer edge and the robot fell; with
            the rule it lands at −0.154 and walks on. With 0.03 m the 10.5 N·s target cells
            pushed from the Swing entry / 0.03 / 0.06 s later 46 / 38 / 38 → 45 / 40 / 42 of
            48 (ICP walker 24 / 20 / 17 → 24 / 21 / 21, SFPE walker 22 / 18 / 21 →
            21 / 19 / 21), but the three mid-swing grids 363 → 357 of 384 (ICP walker
            188 → 187, SFPE walker 175 → 170): a 6 N·s push from the left in the first
            swing re-swung the foot to the ICP 27 cm from the stance foot, and the walk fell
            over that wide stance one step later (without the rule it lands 12 cm from it and
            walks on). So it is off by default.
            Measured from the foot instead of the Drop target (4 cm) it re-swung unpushed
            SFPE-walker steps (the point drifts sideways while the swing leg moves): 45 /
            40 / 37 of 48, grids 360.
        walk_push_accel: walking, a push towards the swing foot's side is seen when the COM
            acceleration the robot's contact force does not explain
            (`push_observer.PushObserver`: a_ext = c̈ − ((c̈_z + g)(c − p) − k̇ × ẑ)/h with
            the measured angular momentum per unit mass k, `GaitInputs`; without it the LIPM
            form c̈ − (g/h)(c − p)) exceeds this across the heading, towards that side [m/s²]
            (0 = off). While it does, the swing foot does not drop (AtFPE waits; the swing
            follows the moving point) and a dropping foot swings again, once per step: the
            thesis's failure mode 3 (section 3.3.1, "pushed away in the F Drop state ...
            switch back to the F Swing state"), detected from the push itself rather than
            from how far the point has moved, and the step timing adapted to it. A walking
            step at 0.1 m/s is 0.17 s from lift-off to touchdown; pushed 10.5 N·s from the
            right 0.03 or 0.06 s into the first (left) swing, the foot landed at the walking
            width (y 0.047) before S had moved, S left that sole on its outer side and the
            right foot could not step across it (fell); held up while pushed it lands at
            y 0.22-0.23 and walks on. Unpushed walking single support reads at most 0.4-0.75
            m/s² towards the swing foot's side (0.1-0.3 m/s; the LIPM form 0.8-1.5); a push at
            the torso reads about 1.5 × its force per mass (its moment turns the body):
            10.5 N·s from the side 5.4, from 45° 3.6 across the heading (the LIPM form 4.0
            and 2.3: with it the 45° push 0.06 s into the first swing went unseen and fell),
            6 N·s from the side 3.1. An ICP-rate threshold instead (0.4 m/s outward) also held
            the foot up while the robot fell sideways without a push and lost 13 of the 48
            target cells.
        walk_push_hold: walking, a foot that swung again from Drop for an observed push
            (once per step) stays up this long after the observer last read the push above
            ``walk_push_accel`` [s] (0 = only while it reads it), following the moving
            point. The SFPE stays near the COM's y through a sideways push in single support
            and moves out only once the push is over: dropped at once, the SFPE walker's foot
            landed at the walking width (10.5 N·s from 45° / 315° 0.06 s into a steady left /
            right swing, fell). 0.06 s: the 48 target cells pushed 0.06 s late 43 -> 45 (SFPE
            walker 19 -> 21, ICP walker 24 of 24 either way), from the entry and 0.03 s late
            unchanged; holding every pushed swing this long, not only a re-swung one, cost
            two cells from the entry.
        push_observer_time_constant: low-pass on that observer's COM acceleration [s].
        walk_hover_landing: walking, a dropping foot that is still within ``hover_height`` of
            the ground this long after its Drop spline has run counts as landed [s] (0 = off:
            it waits for ground contact or ``drop_timeout``). A foot put down where it is
            (the wrong foot, failure mode 2) while the robot leans on the other one touches
            the ground without loading it: traced, 10.5 N·s from 315° in a steady right
            swing (SFPE walker), it hovered 2-3 mm up for the whole 0.4 s drop timeout,
            twice, while the COM drifted out, and the robot fell. The SFPE walker's 10.5 N·s
            cells pushed from the Swing entry 20 -> 22 of 24.
        lift_duration, drop_duration: spline durations [s].
        swing_speed: horizontal swing speed used to size the Swing spline [m/s].
        walk_inward_swing_speed: walking, the Swing spline also lasts at least the foot's
            move towards the stance foot's side (across the heading) over this [m/s] (0 = no
            such bound). The leg is 8.2 kg of the biped's 30: swung inwards at 1.5 m/s (a
            quintic peaks at 1.9×) its reaction threw the body outwards; after a push from the
            left in a right swing the right foot stepped 20 cm inwards to its place beside S in
            0.13 s, S ran 17 cm to the right in 0.2 s, past the foot, and the lateral sway grew
            until the robot fell. At 1.0 m/s it walks on.
        min_swing_duration: shortest Swing spline [s].
        walk_min_swing_time: walking, Swing → Drop (AtFPE) only after this long in Swing [s]
            (the swing timeout and a touchdown end it earlier). A slow walking step is short:
            at 0.1 m/s the swing foot was within at_fpe_distance of its point 25 ms into the
            swing and landed 60 ms later where the walk wanted it, before a push that came
            with the swing had moved S (10.5 N·s from the right in a left swing: the foot
            landed at y 0.045 with S going to 0.1 and the robot fell); kept in the air, the
            swing follows the moving point (`_continuous_retarget`). 0.06 s: mid-swing grids
            (first step / steady A / steady B, ICP + SFPE walker) 57 + 55 / 60 + 57 / 59 + 55
            → 57 + 54 / 62 + 62 / 61 + 60, 343 → 356 of 384; the 10.5 N·s target grids
            (first step, steady left swing, steady right swing; 8 directions; both walkers)
            29 → 37 of 48 (0.08 s: 35; 0.1 s: the SFPE walker fell in normal walking at
            0.1 m/s); 20 s walks at 0.27–0.355 m/s 18 / 18, 10 s sweeps 57 / 57.
        walk_lift_advance: in Lift while walking, the foot moves this far along v_cmd [m].
        push_timeout, lift_timeout, swing_timeout, drop_timeout, settle_timeout: [s].
        settle_duration: minimum time in Settle [s]; while walking also the least time in
            Lean before the rear foot steps. 0.07 s (was 0.1): 20 s walks at 0.27–0.35 m/s
            (two speed grids) fell after 13.1 s on average with 0.1, 18.3 s with 0.07 (0.05:
            16.6, 0.06: 15.4, 0.08: 15.8); standing full grid 133 / 133 at rest.
        press_depth: how far below the ground the Drop target asks the sole to go [m].
        abort_margin: Push returns to Stand if no step is needed and S is this far inside the
            support polygon [m].
        step_confirm_time: a step is needed for at least this long before Push starts [s]
            (rejects single-tick excursions of S at the support polygon edge). 0.03 s (was
            0.01): during a push the filtered SFPE can first swing to the far side (12 cm at
            22.5°, 12 N·s), TakeStep then picked the wrong foot and the re-chosen one swung
            for 0.4 s beside the COM; standing SFPE grid, 16 directions × 8–18 N·s: 154 →
            156 of 176, no isolated falls (0.05 s: 18 N·s from behind and from the front
            fell).
        walk_step_confirm_time: ``step_confirm_time`` while walking is commanded [s]
            (0.03 s there: 20 s walks at 0.27–0.355 m/s 18 → 13 of 18 walked 20 s).
        realign_distance: standing at rest, a voluntary step brings the feet back to the
            stance measured at reset when the placement of one foot relative to the other
            differs from it by more than this [m] (0 = never). A recovery step leaves the
            feet staggered or wide (0.33 m apart along x after 12 N·s from behind, 0.28 m
            across after 15 N·s sideways), and a second push from there had less polygon on
            one side to lean on or no room to step.
        realign_delay: the robot stands at rest (Stand, no step needed, |v_C| below
            ``realign_speed``, both feet down) this long before such a step [s].
        realign_speed: COM speed below which the robot counts as at rest [m/s] (before
            the step, and again before its Lift).
        realign_transfer_margin: the realigning Push moves S onto the stance foot (S̄ =
            its centre) until S is this far inside its sole [m]; there S̄ stops, and the
            foot lifts once the COP is in the stance sole and the COM is at rest again
            (``realign_speed``). Going on to the centre made the COM sink 8–10 cm (the held
            moving foot, out of reach, pulls the hip down) and fall (16 N·s from behind,
            18 N·s at 157.5°); lifting while the COM still moved sideways (0.13 m/s) let it
            run on past the stance foot and forced a recovery step after the realigning one
            (16 N·s at 112.5°). 14 pushes of 12–18 N·s in 10 directions: all realign once
            and end at rest. In single support S̄ stays on the stance foot and the swing
            foot goes to the nominal placement beside it. Any step needed on the way (a
            push) turns the step into an ordinary recovery step aimed at S. A Push that
            times out returns to Stand, and the step is tried again after realign_delay.
        realign_timeout: the longest realigning Push [s]; then back to Stand.
        realign_attempts: realigning Pushes that may time out in a row before the machine
            stops trying until a step (of any kind) changes the stance (0 = no limit). A
            stance the COM cannot get onto (S never 2 cm inside the stance sole, or never at
            rest there) would otherwise shift the weight to and fro every 2 s for ever.
        realign_swing_speed: ``swing_speed`` of a realigning step [m/s]. At 1.5 m/s the
            foot landed up to 3.7 cm short of its place (touchdown before the Drop spline
            ended), and a second 15 N·s push from behind then fell; at 0.8 m/s within 2 cm
            (10 pushes of 12–18 N·s). With all the realign_* defaults, 23 of 24 pairs of
            15 N·s pushes 4 s apart (first from 0°, 180° or 90°, second from 8 directions)
            were survived, 16 of 24 without realigning.
        realign_max_com_speed: ``max_com_speed`` during a realigning step [m/s]. At 0.5
            the transfer onto the stance foot reached 0.46 m/s and sank the COM 8 cm; with
            the IK controller the stance foot lost contact and the robot fell (10 N·s from
            behind). 0.2: the IK controller realigns too, the QP 10 of 10 single pushes and
            6 of 6 pairs (0.15: 5 of 6 pairs; 0.3: the IK controller fell).
        use_step_flag: also trust the estimator's own (unfiltered) step_needed flag; by
            default only the filtered S leaving the support polygon calls for a step.
        transitions: thresholds of the transition functions.
    """

    reference: str = "sfpe"
    walk_reference: str = "icp"
    stepping_enabled: bool = True
    lean_gain: float = 5.0
    single_support_gain: float = 5.0
    max_com_speed: float = 0.5
    max_com_lead: float = 0.0
    step_com_lead: float = 0.04
    walk_step_com_lead: float = 0.0
    max_walk_lead: float = 0.08
    max_walk_acceleration: float = 0.1
    max_height_lead: float = 0.01
    single_support_height_lead: float = 0.0
    continuous_walking: bool = True
    walk_start_lead: float = 0.07
    max_lateral_walk_speed: float = 0.15
    max_turn_rate: float = 0.3
    turn_forward_limit: float = 0.35
    turn_step_angle: float = 0.3
    turn_tolerance: float = 0.05
    lateral_walk_forward_limit: float = 0.2
    walk_lateral_stride_time: float = 0.7
    walk_lateral_max_lag: float = 0.03
    com_height: float = 0.0
    filter_time_constant: float = 0.02
    walk_filter_time_constant: float = 0.02
    median_window: int = 1
    estimate_timeout: float = 0.2
    walk_offset: float = 0.02
    walk_lateral_lookahead: float = 0.08
    walk_transfer_distance: float = 0.08
    walk_transfer_timeout: float = 1.0
    walk_keep_heading: bool = True
    recover_offset: float = 0.06
    max_step_length: float = 0.32
    walk_stagger_length: float = 0.19
    walk_staggered_step_width: float = 0.04
    lift_height: float = 0.03
    lift_min_clearance: float = 0.005
    walk_lifted_shortcut: bool = True
    walk_quick_settle: bool = True
    walk_keep_push_foot: bool = True
    walk_pushed_out_distance: float = 0.0
    walk_push_accel: float = 2.5
    walk_push_hold: float = 0.06
    push_observer_time_constant: float = 0.01
    walk_hover_landing: float = 0.02
    lift_duration: float = 0.08
    drop_duration: float = 0.08
    swing_speed: float = 1.5
    walk_inward_swing_speed: float = 1.0
    min_swing_duration: float = 0.1
    walk_min_swing_time: float = 0.06
    walk_lift_advance: float = 0.03
    push_timeout: float = 0.05
    lift_timeout: float = 0.3
    swing_timeout: float = 0.6
    drop_timeout: float = 0.4
    settle_duration: float = 0.07
    settle_timeout: float = 0.3
    press_depth: float = 0.005
    abort_margin: float = 0.02
    step_confirm_time: float = 0.03
    walk_step_confirm_time: float = 0.01
    use_step_flag: bool = False
    realign_distance: float = 0.05
    realign_delay: float = 0.5
    realign_speed: float = 0.05
    realign_transfer_margin: float = 0.02
    realign_timeout: float = 1.5
    realign_attempts: int = 3
    realign_swing_speed: float = 0.8
    realign_max_com_speed: float = 0.2
    transitions: tr.TransitionParameters = field(default_factory=tr.TransitionParameters)

    def __post_init__(self) -> None:
        if self.reference not in REFERENCES:
            raise ConfigError(
                f'stepping reference must be one of {list(REFERENCES)}; got "{self.reference}"'
            )
        if self.walk_reference not in WALK_REFERENCES:
            raise ConfigError(
                f"walking reference must be one of {list(WALK_REFERENCES)}; "
                f'got "{self.walk_reference}"'
            )
        for name in (
            "lean_gain",
            "filter_time_constant",
            "walk_filter_time_constant",
            "estimate_timeout",
            "max_com_speed",
            "max_walk_acceleration",
            "walk_transfer_distance",
            "walk_transfer_timeout",
            "realign_distance",
            "realign_delay",
            "realign_speed",
            "realign_transfer_margin",
            "realign_timeout",
            "realign_max_com_speed",
            "max_turn_rate",
            "turn_forward_limit",
            "max_lateral_walk_speed",
            "lateral_walk_forward_limit",
            "walk_lateral_max_lag",
            "turn_step_angle",
            "turn_tolerance",
            "walk_min_swing_time",
            "walk_stagger_length",
            "walk_staggered_step_width",
            "walk_inward_swing_speed",
            "walk_pushed_out_distance",
            "walk_push_accel",
            "walk_push_hold",
            "push_observer_time_constant",
            "walk_hover_landing",
        ):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ConfigError(f"{name} must be finite and ≥ 0; got {value}")
        for name in (
            "lift_duration",
            "drop_duration",
            "min_swing_duration",
            "swing_speed",
            "realign_swing_speed",
            "walk_lateral_stride_time",
        ):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"{name} must be > 0; got {getattr(self, name)}")
        for name, least in (("realign_attempts", 0), ("median_window", 1)):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, int) or n < least:
                raise ConfigError(f"{name} must be an integer ≥ {least}; got {n!r}")
        p = self.transitions
        if p.pushed_away_distance <= p.at_fpe_distance:
            raise ConfigError(
                "pushed_away_distance must exceed at_fpe_distance (else Drop and Swing chatter); "
                f"got {p.pushed_away_distance} ≤ {p.at_fpe_distance}"
            )
        require_finite_fields(self)  # every other float field

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> GaitParameters:
        """Build from a flat mapping; transition thresholds use their own field names."""
        own = {f.name for f in dataclasses.fields(cls)} - {"transitions"}
        trans = {f.name for f in dataclasses.fields(tr.TransitionParameters)}
        unknown = sorted(set(values) - own - trans)
        if unknown:
            raise ConfigError(f"unknown gait parameters {unknown}; known: {sorted(own | trans)}")
        t_kwargs = {k: float(v) for k, v in values.items() if k in trans}
        kwargs: dict[str, Any] = {k: v for k, v in values.items() if k in own}
        return cls(transitions=tr.TransitionParameters(**t_kwargs), **kwargs)

    @classmethod
    def from_yaml(cls, path: str | Path, node: str = "gait_node") -> GaitParameters:
        """Read ``<node>: ros__parameters:`` of a ROS 2 parameter file."""
        import yaml

        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
        try:
            values = doc[node]["ros__parameters"]
        except (KeyError, TypeError):
            raise ConfigError(f'{path}: expected "{node}: ros__parameters:" at the top') from None
        return cls.from_mapping(values)


def _yaw(rotation: FloatArray) -> float:
    """Heading of `rotation` [rad]."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def _yaw_rotation(yaw: float) -> FloatArray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _flat_rotation(rotation: FloatArray) -> FloatArray:
    """Yaw-only rotation with the heading of `rotation` (foot put flat on the ground)."""
    return _yaw_rotation(_yaw(rotation))


def _unit_xy(v: FloatArray) -> FloatArray | None:
    n = float(np.hypot(v[0], v[1]))
    if n < 1e-9 or not np.isfinite(n):
        return None
    return np.array([v[0] / n, v[1] / n, 0.0])


def _horizontal_norm(v: ArrayLike) -> float:
    """|(v_x, v_y)|."""
    a = np.asarray(v, dtype=float)
    return float(np.hypot(a[0], a[1]))


def landing_distances(errors: Sequence[FloatArray] | FloatArray) -> FloatArray:
    """Horizontal distances [m] of the landing errors (`GaitStateMachine.landing_errors`),
    in step order, the steps without a known target (NaN) left out."""
    e = np.linalg.norm(np.asarray(errors, dtype=float).reshape(-1, 2), axis=1)
    return np.asarray(e[np.isfinite(e)], dtype=float)


def _inside_both_soles(inp: GaitInputs, point: FloatArray) -> float:
    """Signed distance [m] of `point` inside the hull of both soles (contact or not)."""
    return tr.signed_distance_inside(point, np.vstack([inp.left.corners, inp.right.corners]))


def _taper(speed: float, limit: float) -> float:
    """1 up to half `limit`, then linearly down to 0 at `limit` (always 1 for limit 0)."""
    if limit <= 0.0:
        return 1.0
    return min(max(2.0 * (1.0 - speed / limit), 0.0), 1.0)


def _clip_norm(v: FloatArray, limit: float) -> FloatArray:
    n = float(np.linalg.norm(v))
    return v * (limit / n) if n > limit else v


class _FootPlan:
    """The target of one foot: a spline or a held pose."""

    def __init__(self, pose: PoseSample) -> None:
        self.spline: PoseSpline | None = None
        self.hold = pose

    def sample(self, t: float) -> PoseSample:
        if self.spline is None:
            return self.hold
        return self.spline.sample(t)

    def hold_at(self, pose: PoseSample) -> None:
        self.spline = None
        self.hold = pose

    def plan(self, spline: PoseSpline) -> None:
        self.spline = spline


class GaitStateMachine:
    """Symmetric Stand/Lean/Push/Lift/Swing/Drop/Settle machine producing `GaitTargets`."""

    def __init__(
        self, params: GaitParameters, left_geometry: FootGeometry, right_geometry: FootGeometry
    ):
        self.params = params
        self._geometry = {Foot.LEFT: left_geometry, Foot.RIGHT: right_geometry}
        self._initialised = False
        self.state = GaitState.STAND
        self.foot = Foot.NONE
        self._t_entry = 0.0
        self._t_last = 0.0
        self._filtered: FloatArray | None = None
        self._t_valid: float | None = None
        self._desired = np.zeros(3)
        self._com_target = np.zeros(3)
        self._walk_velocity = np.zeros(3)
        self._com_height = params.com_height
        self._plans: dict[Foot, _FootPlan] = {}
        self._planned_target: FloatArray | None = None
        self._tie_breaker = Foot.LEFT
        self._step_flag = False
        self._recent: list[FloatArray] = []
        self._need_since: float | None = None
        self._nominal_stance = np.zeros(2)  # measured at reset
        self._heading_yaw = 0.0  # walking heading: the feet's mean yaw at reset, turned by wz
        self._heading = np.eye(3)  # its rotation (the frame of cmd_vel, walk_keep_heading)
        self._walking = False  # walking commanded at this tick
        self._lateral_ref: float | None = None  # commanded lateral position (sideways walk)
        self._turning = False  # turning on the spot: turn steps until the feet face the heading
        self._turn_centre = np.zeros(3)  # the support centre when the turn started
        self._turn_step = False  # the step under way is a turn step
        self._push_seen: dict[Foot, float] = {}
        self._pushed_out = False  # this walking step was re-swung from Drop (pushed out)
        self._push_observer = PushObserver(
            params.push_observer_time_constant, params.transitions.ground_height
        )
        self._realign_target: FloatArray | None = None
        self._realign_hold: FloatArray | None = None
        self._rest_since: float | None = None
        self.steps_taken = 0
        self.footsteps: list[tuple[float, Foot, FloatArray]] = []
        # per footstep: measured sole centre at touchdown − where the foot was sent (the Drop
        # target; the swing target when it touched down in Swing), x and y [m]
        self.landing_errors: list[FloatArray] = []
        self.realign_steps = 0
        self.turn_steps = 0  # steps of turning on the spot
        self.realign_footsteps: list[tuple[float, Foot, FloatArray]] = []
        self.realign_timeouts = 0  # in a row, since the last step
        self.transitions_log: list[tuple[float, str, Foot]] = []

    @property
    def heading(self) -> float:
        """The walking heading [rad]: the feet's mean yaw at reset, turned by cmd_vel's yaw
        rate while walking (the frame of cmd_vel; swing feet land with it)."""
        return self._heading_yaw

    # ------------------------------------------------------------------ helpers
    def _ground_pose(self, foot: Foot, f: FootState, depth: float = 0.0) -> PoseSample:
        """Measured foot put flat on the ground (sole centre at ground − depth)."""
        R = _flat_rotation(f.rotation)
        centre = f.centre.copy()
        centre[2] = self.params.transitions.ground_height - depth
        return PoseSample.at_rest(self._geometry[foot].body_position_for(centre, R), R)

    def _support_centre(self, inp: GaitInputs) -> FloatArray:
        c = 0.5 * (inp.left.centre + inp.right.centre)
        c[2] = self.params.transitions.ground_height
        return c

    @staticmethod
    def _relative_stance(inp: GaitInputs) -> FloatArray:
        """The right sole centre relative to the left one, in the left foot's heading frame
        (x, y) [m]."""
        R = _flat_rotation(inp.left.rotation)
        return np.asarray((R.T @ (inp.right.centre - inp.left.centre))[:2], dtype=float)

    def _realign_foot(self, inp: GaitInputs, tin: tr.TransitionInputs) -> Foot:
        """The foot that realigns: the front one when the feet are staggered (by more than
        half ``realign_distance`` along the heading), else TakeStep's choice.

        With the rear foot moving up the COM had to go over the front foot with the rear leg
        stretched behind; it sank, the swing foot scuffed the ground mid-swing and the robot
        fell (after 12 N·s from behind). The front foot stepping back came to rest every
        time (10 pushes of 12–18 N·s from 0°, 45°, 90°, 135°, 180°).
        """
        stagger = float(self._relative_stance(inp)[0] - self._nominal_stance[0])
        if abs(stagger) > 0.5 * self.params.realign_distance:
            return Foot.RIGHT if stagger > 0.0 else Foot.LEFT
        return Foot.LEFT if tr.take_step(Foot.LEFT, tin) else Foot.RIGHT

    def _realign_goal(self, inp: GaitInputs, foot: Foot) -> FloatArray:
        """Where `foot` goes to restore the reset stance beside the other foot (ground, m)."""
        stance = inp.foot(foot.other)
        rel = np.array([*self._nominal_stance, 0.0])
        goal = stance.centre + _flat_rotation(stance.rotation) @ (
            rel if foot is Foot.RIGHT else -rel
        )
        goal[2] = self.params.transitions.ground_height
        return np.asarray(goal, dtype=float)

    def _realign_wanted(self, inp: GaitInputs, tin: tr.TransitionInputs, t: float) -> bool:
        """Standing at rest for ``realign_delay`` with the feet off the reset stance."""
        p = self.params
        at_rest = (
            p.realign_distance > 0.0
            and p.stepping_enabled
            and inp.left.in_contact
            and inp.right.in_contact
            and _horizontal_norm(inp.com_velocity) < p.realign_speed
            and not tr.walking(tin)
            and not tr.step_needed(tin)
        )
        given_up = 0 < p.realign_attempts <= self.realign_timeouts
        if not at_rest or given_up:
            self._rest_since = None
            return False
        if self._rest_since is None:
            self._rest_since = t
        off = float(np.linalg.norm(self._relative_stance(inp) - self._nominal_stance))
        return off > p.realign_distance and t - self._rest_since + TIME_TOLERANCE >= p.realign_delay

    def _start_push(self, foot: Foot, t: float) -> None:
        """Leave Stand/Lean for F Push: both feet held where their plans are now."""
        for f in (Foot.LEFT, Foot.RIGHT):
            self._plans[f].hold_at(self._plans[f].sample(t))
        self._enter(GaitState.PUSH, foot, t)

    def _enter(self, state: GaitState, foot: Foot, t: float) -> None:
        self.state = state
        self.foot = foot
        self._t_entry = t
        self._rest_since = None
        self._realign_hold = None
        self.transitions_log.append((t, state.value, foot))

    def reset(self, inp: GaitInputs) -> None:
        """Start in Stand at the measured state (feet held where they are)."""
        p = self.params
        self._initialised = True
        self.state = GaitState.STAND
        self.foot = Foot.NONE
        self._t_entry = inp.time
        self._t_last = inp.time
        self._filtered = None
        self._t_valid = None
        self._recent = []
        self._com_target = np.asarray(inp.com, dtype=float).copy()
        self._walk_velocity = np.zeros(3)
        self._com_height = p.com_height if p.com_height > 0.0 else float(inp.com[2])
        self._desired = self._support_centre(inp)
        self._plans = {
            Foot.LEFT: _FootPlan(self._ground_pose(Foot.LEFT, inp.left)),
            Foot.RIGHT: _FootPlan(self._ground_pose(Foot.RIGHT, inp.right)),
        }
        self._planned_target = None
        self._tie_breaker = Foot.LEFT
        self._nominal_stance = self._relative_stance(inp)
        self._heading_yaw = mean_yaw(_yaw(inp.left.rotation), _yaw(inp.right.rotation))
        self._heading = _yaw_rotation(self._heading_yaw)
        self._walking = False
        self._lateral_ref = None
        self._turning = False
        self._turn_step = False
        self._realign_target = None
        self._rest_since = None
        self._pushed_out = False
        self._push_observer.reset()
        self._push_seen = {}
        self.steps_taken = 0
        self.footsteps = []
        self.landing_errors = []
        self.realign_steps = 0
        self.turn_steps = 0
        self.realign_footsteps = []
        self.realign_timeouts = 0
        self.transitions_log = [(inp.time, GaitState.STAND.value, Foot.NONE)]

    # ------------------------------------------------------------------ reference
    def _walking_commanded(self, inp: GaitInputs) -> bool:
        """cmd_vel asks for walking (horizontal speed above ``walking_speed``)."""
        return _horizontal_norm(inp.cmd_vel) > self.params.transitions.walking_speed

    def _active_reference(self, inp: GaitInputs) -> str:
        """The estimator S comes from: ``walk_reference`` while walking is commanded."""
        p = self.params
        if self._walking_commanded(inp) and p.walk_reference != "same":
            return p.walk_reference
        return p.reference

    def _update_reference(self, inp: GaitInputs, dt: float) -> bool:
        """Low-pass filter the chosen reference; True while it is not timed out."""
        p = self.params
        walking = self._walking_commanded(inp)
        source = inp.estimates
        # the walking points lock the swing leg's sideways momentum: for straight walks only
        # (no sideways speed above walking_speed); walking sideways that swing is the walk's
        straight = abs(float(inp.cmd_vel[1])) <= p.transitions.walking_speed
        if walking and straight and inp.walking_estimates is not None:
            source = inp.walking_estimates
        est = source.get(self._active_reference(inp))
        if est is not None and est.valid and np.all(np.isfinite(est.point)):
            self._recent.append(np.asarray(est.point, dtype=float))
            if len(self._recent) > p.median_window:
                self._recent.pop(0)
            # Median pre-filter: rejects the few-sample jumps of the raw point (e.g. the SFPE
            # switching between its no-step and step branches), then the first-order low-pass.
            x = np.median(np.asarray(self._recent), axis=0)
            if self._filtered is None:
                self._filtered = x.copy()
            else:
                tau = p.walk_filter_time_constant if walking else p.filter_time_constant
                a = dt / (tau + dt) if tau > 0.0 else 1.0
                self._filtered = self._filtered + a * (x - self._filtered)
            self._t_valid = inp.time
            self._step_flag = bool(est.step_needed)
        if self._t_valid is None:
            return False
        return inp.time - self._t_valid <= p.estimate_timeout

    def _tracking_point(
        self, inp: GaitInputs, S: FloatArray, swing: Foot
    ) -> tuple[FloatArray, FloatArray]:
        """(raw, clamped) tracking point for swing foot `swing` (section 3.2.1, F Drop);
        the nominal placement during a realigning step."""
        p = self.params
        if self._realign_target is not None and swing is not Foot.NONE:
            return self._realign_target.copy(), self._realign_target.copy()
        walking = self._walking_commanded(inp)
        stance = inp.foot(swing.other) if swing is not Foot.NONE else None
        if walking:
            u = _unit_xy(np.asarray(inp.cmd_vel[:2], dtype=float))
            offset = -p.walk_offset
        else:
            base = stance.centre if stance is not None else self._support_centre(inp)
            u = _unit_xy(S - base)
            if u is None:
                u = _unit_xy(inp.com_velocity)
            offset = p.recover_offset
        raw = S.copy()
        if u is not None:
            raw = raw + offset * u
        if (
            walking
            and u is not None
            and stance is not None
            and p.walk_lateral_lookahead > 0.0
            and self.state in STEPPING
        ):
            left = self._heading_left()  # (for forward walking: across u, either sign)
            across = float(np.dot(S - stance.centre, left))
            b = dcm_time_constant(float(inp.com[2]) - p.transitions.ground_height)
            if b > 0.0:
                raw = raw + left * across * math.expm1(p.walk_lateral_lookahead / b)
        raw[2] = p.transitions.ground_height
        if stance is None:
            return raw, raw.copy()
        # Clamp into the reachable region: at least min_step_width to the swing side of the
        # stance foot (walking sideways: the lead foot out by a stride, see
        # `_sideways_width`) and at most max_step_length from it.
        R = _flat_rotation(stance.rotation)
        rel = R.T @ (raw - stance.centre)
        side = 1.0 if swing is Foot.LEFT else -1.0
        width = p.transitions.min_step_width
        if walking and abs(rel[0]) >= p.walk_stagger_length:
            # The soles are clear of each other along the stance foot: the swing foot may land
            # nearer its line (ahead of or behind it), under a COM pushed towards the stance side.
            width = min(width, p.walk_staggered_step_width)
        if walking and self._realign_target is None:
            width = max(width, self._sideways_width(inp, swing))
        rel[1] = side * max(side * rel[1], width)
        rel[2] = 0.0
        n = float(np.hypot(rel[0], rel[1]))
        if n > p.max_step_length:
            rel[:2] *= p.max_step_length / n
        clamped = stance.centre + R @ rel
        clamped[2] = p.transitions.ground_height
        return raw, clamped

    # ------------------------------------------------------------------ splines
    def _plan_swing(
        self, foot: Foot, t: float, target: FloatArray, height: float, duration: float
    ) -> None:
        plan = self._plans[foot]
        start = plan.sample(t)
        stance_pose = self._plans[foot.other].sample(t)
        R_goal = _flat_rotation(stance_pose.rotation)
        if (self._walking and self.params.walk_keep_heading) or self._turn_step:
            R_goal = self._heading
        centre = target.copy()
        centre[2] = self.params.transitions.ground_height + height
        goal = self._geometry[foot].body_position_for(centre, R_goal)
        plan.plan(PoseSpline.between(start, goal, R_goal, duration, start_time=t))
        self._planned_target = target.copy()

    def _swing_duration(self, foot: Foot, t: float, target: FloatArray) -> float:
        start = self._plans[foot].sample(t).position
        goal = self._geometry[foot].body_position_for(target, np.eye(3))
        d = float(np.hypot(*(goal[:2] - start[:2])))
        p = self.params
        speed = p.realign_swing_speed if self._realign_target is not None else p.swing_speed
        duration = max(p.min_swing_duration, d / speed)
        if self._walking and p.walk_inward_swing_speed > 0.0:
            inward = -self._outward(foot, goal - start)
            duration = max(duration, inward / p.walk_inward_swing_speed)
        return duration

    # ------------------------------------------------------------------ main
    def update(self, inp: GaitInputs) -> GaitTargets:
        """Advance one tick and return the targets for it."""
        if not self._initialised:
            self.reset(inp)
        p = self.params
        t = inp.time
        external = self._push_observer.update(
            t, inp.com, inp.com_velocity, inp.cop, inp.specific_angular_momentum
        )
        if p.walk_push_accel > 0.0:
            for G in (Foot.LEFT, Foot.RIGHT):
                if self._outward(G, external) > p.walk_push_accel:
                    self._push_seen[G] = t
        dt = max(t - self._t_last, 0.0)
        self._t_last = t
        inp, clipped = self._command_in_world(inp, dt)
        self._track_lateral_ref(inp, dt)
        self._step_flag = False
        estimate_ok = self._update_reference(inp, dt)
        com_ground = np.array([inp.com[0], inp.com[1], p.transitions.ground_height])
        S = self._filtered.copy() if (estimate_ok and self._filtered is not None) else com_ground
        status = "ok" if estimate_ok else "estimate timeout"
        if not p.stepping_enabled:
            status = "stepping disabled" if estimate_ok else status
        elif clipped and estimate_ok:
            status = "lateral cmd_vel clipped"

        self._walking = self._walking_commanded(inp)
        swing_for_tp = self.foot if self.foot is not Foot.NONE else Foot.NONE
        raw_tp, tp = self._tracking_point(inp, S, swing_for_tp)
        tin = tr.TransitionInputs(
            left=inp.left,
            right=inp.right,
            reference_point=S,
            reference_step_needed=self._step_flag and estimate_ok and p.use_step_flag,
            tracking_point=tp,
            cop=inp.cop,
            commanded_velocity=np.asarray(inp.cmd_vel, dtype=float),
            tie_breaker=self._tie_breaker,
            planned_target=self._planned_target,
            params=p.transitions,
        )
        if not estimate_ok:
            if self.state is not GaitState.STAND:
                self._to_stand(inp, t)
        else:
            realigning = self._realign_target is not None
            self._transition(inp, tin, raw_tp, tp, t)
            if self.foot is not swing_for_tp or realigning != (self._realign_target is not None):
                raw_tp, tp = self._tracking_point(inp, S, self.foot)
            if self._realign_target is not None:
                status = "turning" if self._turn_step else "realigning"
        self._continuous_retarget(inp, tin, tp, t)

        # --------------------------------------------- desired reference S̄ and eq. (L)
        walking_cmd = np.array([inp.cmd_vel[0], inp.cmd_vel[1], 0.0], dtype=float)
        walk_dir = _unit_xy(walking_cmd) if tr.walking(tin) else None
        if walk_dir is None:
            self._walk_velocity = np.zeros(3)
        elif p.max_walk_acceleration > 0.0:
            # Acceleration-limited walking velocity (a stop is not ramped: not walking, the
            # machine steps onto S as for any recovery).
            step = _clip_norm(walking_cmd - self._walk_velocity, p.max_walk_acceleration * dt)
            self._walk_velocity = self._walk_velocity + step
        else:
            self._walk_velocity = walking_cmd
        walking_cmd = self._walk_velocity.copy()
        gain = p.lean_gain
        stance_centre = None
        if self.foot is not Foot.NONE:
            stance_centre = inp.foot(self.foot.other).centre.copy()
            stance_centre[2] = p.transitions.ground_height
        if self.state is GaitState.STAND or not estimate_ok:
            self._desired = self._support_centre(inp)
            walking_cmd = np.zeros(3)
        elif walk_dir is not None:
            # Walking: S̄ moves with v_cmd (set to S on entering Lean); across the walking
            # direction it goes to the stance foot in Push, to the coming support centre in
            # single support and to the support centre in Settle.
            self._desired = self._desired + walking_cmd * dt
            lag = self._desired[:2] - S[:2]
            n_lag = float(np.linalg.norm(lag))
            if n_lag > p.max_walk_lead:
                self._desired[:2] = S[:2] + lag * (p.max_walk_lead / n_lag)
            side = self._heading_left()
            lateral_goal: FloatArray | None = None
            if self.state is GaitState.PUSH and stance_centre is not None:
                if self._stance_foot_ahead(inp, S):
                    # Staggered stance: the COP goes into the stance foot along v_cmd too
                    # (walking straight sideways, not along the heading: S̄ following the
                    # feet's x walked the robot 0.16 m forward in 20 s; now ≤ 1 cm).
                    along = np.array([self._heading[0, 0], self._heading[1, 0], 0.0])
                    held = float(np.dot(self._desired, along))
                    self._desired = stance_centre.copy()
                    forward = float(np.dot(along[:2], np.asarray(inp.cmd_vel[:2], dtype=float)))
                    if abs(forward) <= p.transitions.walking_speed:
                        self._desired += along * (held - float(np.dot(self._desired, along)))
                else:
                    lateral_goal = stance_centre
            elif stance_centre is not None:
                lateral_goal = 0.5 * (stance_centre + tp)
                gain = p.single_support_gain
            elif self.state is GaitState.SETTLE:
                lateral_goal = self._support_centre(inp)
            if lateral_goal is not None:
                self._desired = self._desired + side * float(
                    np.dot(lateral_goal - self._desired, side)
                )
            self._desired[2] = p.transitions.ground_height
        elif self.state is GaitState.LEAN or self.state is GaitState.SETTLE:
            self._desired = self._support_centre(inp)
        elif stance_centre is not None and (
            self.state is GaitState.PUSH or self._realign_target is not None
        ):
            # Push, and the whole of a realigning step: the COM over the stance foot (a
            # realigning Push stops S where it got inside the stance sole).
            realign_push = self.state is GaitState.PUSH and self._realign_target is not None
            hold = self._realign_hold if realign_push else None
            self._desired = stance_centre if hold is None else hold.copy()
        elif stance_centre is not None:
            # Single support: S̄ is the centre of the support polygon the step will make.
            self._desired = 0.5 * (stance_centre + tp)
            self._desired[2] = p.transitions.ground_height
            gain = p.single_support_gain
        v_des = gain * (self._desired - S) + walking_cmd
        v_des[2] = 0.0
        speed_limit = p.max_com_speed if self._realign_target is None else p.realign_max_com_speed
        v_des = _clip_norm(v_des, speed_limit)
        self._com_target = self._com_target + v_des * dt
        lead = self._com_target[:2] - np.asarray(inp.com[:2], dtype=float)
        n = float(np.linalg.norm(lead))
        max_lead = p.max_com_lead
        if self.state in STEPPING:
            max_lead = p.walk_step_com_lead if self._walking_commanded(inp) else p.step_com_lead
        if n > max_lead:
            self._com_target[:2] = np.asarray(inp.com[:2], dtype=float) + lead * (max_lead / n)
        z = float(inp.com[2])
        rise = p.max_height_lead
        if self.state in (GaitState.LIFT, GaitState.SWING, GaitState.DROP):
            # Single support: by default never ask the stance leg to extend (the COM may only
            # hold or sink); with the IK, extending it while the swing leg lifts threw the
            # robot off the ground.
            rise = p.single_support_height_lead
        self._com_target[2] = min(max(self._com_height, z - p.max_height_lead), z + rise)

        if self.foot is Foot.NONE:
            stance, swing = Foot.NONE, Foot.NONE
        else:
            stance, swing = self.foot.other, self.foot
        return GaitTargets(
            time=t,
            state=self.state,
            stance_foot=stance,
            swing_foot=swing,
            com_position=self._com_target.copy(),
            com_velocity=v_des,
            left_foot=self._plans[Foot.LEFT].sample(t),
            right_foot=self._plans[Foot.RIGHT].sample(t),
            reference_estimator=self._active_reference(inp),
            reference_point=S,
            tracking_point=tp,
            desired_reference=self._desired.copy(),
            estimate_ok=estimate_ok,
            status=status,
            steps_taken=self.steps_taken,
        )

    def _to_stand(self, inp: GaitInputs, t: float) -> None:
        for f in (Foot.LEFT, Foot.RIGHT):
            self._plans[f].hold_at(self._ground_pose(f, inp.foot(f)))
        self._planned_target = None
        self._realign_target = None
        self._turn_step = False
        self._pushed_out = False
        self._enter(GaitState.STAND, Foot.NONE, t)

    def _continuous_retarget(
        self, inp: GaitInputs, tin: tr.TransitionInputs, tp: FloatArray, t: float
    ) -> None:
        """Swing: re-plan the swing spline when the tracking point moved (failure mode 2).

        Drop does not chase the point: a large move there is `pushed_away` (Drop → Swing).
        """
        if self.state is not GaitState.SWING:
            return
        tin = dataclasses.replace(tin, tracking_point=tp, planned_target=self._planned_target)
        if not tr.retarget_needed(tin):
            return
        F = self.foot
        spline = self._plans[F].spline
        remaining = max(spline.end_time - t, 0.0) if spline is not None else 0.0
        duration = max(remaining, self._swing_duration(F, t, tp) * 0.5, 0.05)
        self._plan_swing(F, t, tp, self.params.lift_height, duration)

    def _transition(
        self,
        inp: GaitInputs,
        tin: tr.TransitionInputs,
        raw_tp: FloatArray,
        tp: FloatArray,
        t: float,
    ) -> None:
        """Evaluate the transition functions of the current state (at most one transition)."""
        p = self.params
        # Time in the state, rounded up by TIME_TOLERANCE: the same tick must pass a timeout
        # whether t is MuJoCo's accumulated time (in-process) or an exact ns stamp (ROS).
        elapsed = t - self._t_entry + TIME_TOLERANCE
        state, F = self.state, self.foot
        stepping = p.stepping_enabled
        if state in (GaitState.STAND, GaitState.LEAN):
            need = tr.step_needed(tin)
            walk = tr.walking(tin)
            if (
                walk
                and stepping
                and state is GaitState.LEAN
                and self.steps_taken > 0
                and p.continuous_walking
                and elapsed >= p.settle_duration
            ):
                # Walking after the first step: the rear foot (behind along v_cmd) steps next
                # without waiting for S to leave the support polygon; the stretched rear leg
                # cannot wait that long, and S moves ahead while the foot swings.
                u = _unit_xy(np.asarray(inp.cmd_vel[:2], dtype=float))
                if u is not None and self._lateral_speed(inp) != 0.0:
                    # Sideways: the feet alternate (the trailing foot stays the rear one
                    # along v_cmd, which would step it in again and again).
                    self._start_push(self._tie_breaker, t)
                    return
                if u is not None:
                    ahead = {
                        f: float(np.dot(inp.foot(f).centre, u)) for f in (Foot.LEFT, Foot.RIGHT)
                    }
                    rear = min(ahead, key=ahead.__getitem__)
                    self._start_push(rear, t)
                    return
            if walk and stepping and state is GaitState.LEAN and self._walk_start(inp, tin):
                v_lat = self._lateral_speed(inp)
                if v_lat != 0.0:  # sideways: the lead foot first (TakeStep: the far one)
                    foot = Foot.LEFT if v_lat > 0.0 else Foot.RIGHT
                else:
                    foot = tr.choose_swing_foot(tin)
                self._start_push(foot, t)
                return
            if need:
                if self._need_since is None:
                    self._need_since = t
            else:
                self._need_since = None
            since = t if self._need_since is None else self._need_since
            confirm = p.walk_step_confirm_time if walk else p.step_confirm_time
            confirmed = need and t - since + TIME_TOLERANCE >= confirm
            if stepping and confirmed:
                foot = tr.choose_swing_foot(tin)
                self._start_push(foot, t)
            elif state is GaitState.STAND and not walk and self._turn_wanted(inp, tin):
                foot = self._turn_foot(inp)
                self._realign_target = self._turn_goal(foot)
                self._turn_step = True
                self._start_push(foot, t)
            elif state is GaitState.STAND and self._realign_wanted(inp, tin, t):
                foot = self._realign_foot(inp, tin)
                self._realign_target = self._realign_goal(inp, foot)
                self._start_push(foot, t)
            elif state is GaitState.STAND and walk:
                self._desired = tin.reference_point.copy()
                self._enter(GaitState.LEAN, Foot.NONE, t)
            elif state is GaitState.LEAN and not walk and not need:
                self._enter(GaitState.STAND, Foot.NONE, t)
            return
        if state is GaitState.PUSH and self._realign_target is not None:
            if tr.walking(tin) or tr.step_needed(tin):
                self._realign_target = None  # pushed, or told to walk: an ordinary step
                self._realign_hold = None
                self._turn_step = False
            else:
                inside = tr.signed_distance_inside(tin.reference_point, inp.foot(F.other).corners)
                entered = inside >= p.realign_transfer_margin
                if self._turn_step and self._realign_hold is not None:
                    entered = True  # (S settles back a few mm from where it entered)
                if entered and self._realign_hold is None:
                    self._realign_hold = tin.reference_point.copy()  # S̄ stops here
                at_rest = _horizontal_norm(inp.com_velocity) < p.realign_speed
                if entered and at_rest and tr.cop_in_foot(F.other, tin):
                    self._lift(inp, tin, F, t)
                elif elapsed >= p.realign_timeout:
                    self.realign_timeouts += 1
                    self._to_stand(inp, t)
                return
        if state is GaitState.PUSH:
            if self._push_aborted(inp, tin):
                # Checked first: a foot that lost contact (the stretched rear leg after a long
                # step) makes the polygon shrink and calls for a step; when it touches again
                # the step may no longer be needed, and re-choosing the foot then picked the
                # loaded front foot (12 N·s from behind fell so, with the momentum QP).
                self._enter(GaitState.STAND, Foot.NONE, t)
                return
            transferring = self._stance_foot_ahead(inp, tin.reference_point)
            # (the rear foot of a staggered stance keeps the step while S moves forward: with
            # S midway between the feet TakeStep's choice would swap it for the front foot)
            # (nor, walking sideways, the foot the alternation chose; nor, walking after the
            # first step, at all: walk_keep_push_foot)
            keep = (
                transferring
                or (tr.walking(tin) and self._lateral_speed(inp) != 0.0)
                or (p.walk_keep_push_foot and tr.walking(tin) and self.steps_taken > 0)
            )
            chosen = F if keep else tr.choose_swing_foot(tin)
            if chosen is not F:  # the filtered reference settled on the other side
                self._enter(GaitState.PUSH, chosen, t)
                return
            if (
                p.walk_lifted_shortcut
                and tr.walking(tin)
                and tr.clear_of_ground(F, tin, p.lift_min_clearance)
            ):
                # Walking, F already off the ground (the stretched rear leg comes off in
                # Settle, about 0.15 s before Lift would raise it): Lift has nothing to do.
                self._swing(F, t, tp)
                return
            if transferring:
                done = elapsed >= p.walk_transfer_timeout
            else:
                done = tr.cop_in_foot(F.other, tin) or elapsed >= p.push_timeout
            if done:
                self._lift(inp, tin, F, t)
            return
        if self._realign_target is not None and tr.step_needed(tin):
            # Pushed while realigning: from here it is a recovery step aimed at S.
            self._realign_target = None
            self._turn_step = False
            raw_tp, tp = self._tracking_point(inp, tin.reference_point, F)
        wrong = F is not Foot.NONE and tr.wrong_foot(
            F, dataclasses.replace(tin, tracking_point=raw_tp)
        )
        if state is GaitState.LIFT:
            if wrong:
                self._drop(F, t, inp.foot(F).centre)
            elif (
                tr.clear_of_ground(F, tin)
                or elapsed >= p.lift_timeout
                or (
                    # the lift spline has run and F is off the ground by lift_min_clearance
                    elapsed >= p.lift_duration and tr.clear_of_ground(F, tin, p.lift_min_clearance)
                )
            ):
                self._swing(F, t, tp)
            return
        if state is GaitState.SWING:
            at = tr.at_fpe(F, dataclasses.replace(tin, tracking_point=tp))
            if tr.ground_contact(F, tin) and elapsed >= p.min_swing_duration:
                # Failure mode 2: the raised foot could not reach the point and touched down;
                # it becomes the new support and a new round of recovery starts.
                self._land(inp, F, t)
            elif wrong:
                self._drop(F, t, inp.foot(F).centre)
            elif (
                at
                and (elapsed >= p.walk_min_swing_time or not tr.walking(tin))
                and not self._pushed_outward(tin, F)
            ) or elapsed >= p.swing_timeout:
                self._drop(F, t, tp)
            return
        if state is GaitState.DROP:
            if tr.ground_contact(F, tin) or self._hover_landed(inp, tin, F, elapsed):
                self._land(inp, F, t)
            elif (
                stepping
                and not wrong
                and tr.pushed_away(F, dataclasses.replace(tin, tracking_point=tp))
            ):
                self._swing(F, t, tp)
            elif stepping and not wrong and self._walk_pushed_out(inp, tin, F, tp):
                self._pushed_out = True
                self._swing(F, t, tp)
            elif (
                stepping
                and not wrong
                and not self._pushed_out
                and not inp.foot(F).in_contact
                and self._pushed_outward(tin, F)
            ):
                self._pushed_out = True  # (once per step, as walk_pushed_out_distance)
                self._swing(F, t, tp)
            elif elapsed >= p.drop_timeout:
                self._land(inp, F, t)
            return
        if state is GaitState.SETTLE:
            # Addition: a reference that already left the new support polygon ends Settle
            # early so that the next recovery step is not delayed by the settle timeout.
            # Walking: a foot that has already left the ground (the stretched rear leg after
            # a long step) starts its swing now instead of the settle timeout later, while
            # the COM runs on over the front foot (QP walking sweep over 3 shifted speed
            # grids: 3.9 → 4.4 s mean time to fall).
            lifted = tr.walking(tin) and not (inp.left.in_contact and inp.right.in_contact)
            need = tr.step_needed(tin)
            quick = p.walk_quick_settle and p.stepping_enabled and tr.walking(tin)
            least = 0.0 if quick and need else p.settle_duration
            settled = elapsed >= least and (
                tr.full_contact(tin) or (p.stepping_enabled and (need or lifted))
            )
            if settled or elapsed >= p.settle_timeout:
                for f in (Foot.LEFT, Foot.RIGHT):
                    self._plans[f].hold_at(self._ground_pose(f, inp.foot(f)))
                if tr.walking(tin):
                    self._enter(GaitState.LEAN, Foot.NONE, t)
                else:
                    self._enter(GaitState.STAND, Foot.NONE, t)

    def _swing(self, F: Foot, t: float, tp: FloatArray) -> None:
        """→ Swing: F flies to the tracking point `tp`."""
        self._plan_swing(F, t, tp, self.params.lift_height, self._swing_duration(F, t, tp))
        self._enter(GaitState.SWING, F, t)

    def _lift(self, inp: GaitInputs, tin: tr.TransitionInputs, F: Foot, t: float) -> None:
        """Push → Lift: raise F (walking, also a little along v_cmd)."""
        p = self.params
        lift_target = inp.foot(F).centre.copy()
        u = _unit_xy(np.asarray(inp.cmd_vel[:2], dtype=float)) if tr.walking(tin) else None
        if u is not None:
            lift_target = lift_target + p.walk_lift_advance * u
        self._plan_swing(F, t, lift_target, p.lift_height, p.lift_duration)
        self._planned_target = None
        self._enter(GaitState.LIFT, F, t)

    def _command_in_world(self, inp: GaitInputs, dt: float) -> tuple[GaitInputs, bool]:
        """cmd_vel (heading frame) → (vx, vy, wz) in the world frame, and whether more than
        ``walking_speed`` of it was cut off across the heading.

        The part across the heading is clipped to ``max_lateral_walk_speed`` (less at
        forward speeds above half ``lateral_walk_forward_limit``). While walking is commanded
        (and the machine is not in Stand) the heading turns by the yaw rate, clipped to
        ``max_turn_rate``; swing feet land with it (walk_keep_heading), so the walk turns a
        step at a time. Without a walking speed the yaw rate turns on the spot
        (``turn_step_angle``).
        """
        p = self.params
        cmd = np.zeros(3)
        given = np.asarray(inp.cmd_vel, dtype=float).ravel()[:3]
        cmd[: given.size] = given
        turn = p.max_turn_rate * _taper(abs(cmd[0]), p.turn_forward_limit)
        wz = float(np.clip(cmd[2], -turn, turn))
        limit = p.max_lateral_walk_speed * _taper(abs(cmd[0]), p.lateral_walk_forward_limit)
        cut = abs(cmd[1]) - limit
        if cut > 0.0:
            cmd[1] -= math.copysign(cut, cmd[1])
        walking = math.hypot(cmd[0], cmd[1]) > p.transitions.walking_speed
        if wz != 0.0 and walking and self.state is not GaitState.STAND:
            self._heading_yaw = math.remainder(self._heading_yaw + wz * dt, math.tau)
            self._heading = _yaw_rotation(self._heading_yaw)
        elif wz != 0.0 and not walking and p.turn_step_angle > 0.0 and p.stepping_enabled:
            # Turning on the spot: the heading turns, at most turn_step_angle ahead of the
            # feet's mean yaw; turn steps bring the feet round to it.
            if not self._turning:
                self._turn_centre = self._support_centre(inp)
            self._turning = True
            feet = mean_yaw(_yaw(inp.left.rotation), _yaw(inp.right.rotation))
            ahead = math.remainder(self._heading_yaw + wz * dt - feet, math.tau)
            ahead = min(max(ahead, -p.turn_step_angle), p.turn_step_angle)
            self._heading_yaw = math.remainder(feet + ahead, math.tau)
            self._heading = _yaw_rotation(self._heading_yaw)
        world = self._heading[:2, :2] @ cmd[:2]
        out = np.array([world[0], world[1], wz])
        return dataclasses.replace(inp, cmd_vel=out), cut > p.transitions.walking_speed

    # ------------------------------------------------------------------ sideways walking
    def _heading_left(self) -> FloatArray:
        """Horizontal unit vector to the left of the walking heading."""
        return np.array([self._heading[0, 1], self._heading[1, 1], 0.0])

    def _outward(self, foot: Foot, move: FloatArray) -> float:
        """The part of horizontal `move` across the heading towards `foot`'s side [m]."""
        side = 1.0 if foot is Foot.LEFT else -1.0
        return side * float(np.dot(move[:2], self._heading_left()[:2]))

    def _lateral_speed(self, inp: GaitInputs) -> float:
        """The commanded (world) velocity across the walking heading [m/s], 0 within
        ``walking_speed``: nonzero = walking sideways (or diagonally)."""
        v = float(np.dot(self._heading_left()[:2], np.asarray(inp.cmd_vel[:2], dtype=float)))
        return v if abs(v) > self.params.transitions.walking_speed else 0.0

    def _ramped_lateral_speed(self) -> float:
        """The acceleration-limited walking velocity across the heading [m/s]."""
        return float(np.dot(self._heading_left(), self._walk_velocity))

    def _track_lateral_ref(self, inp: GaitInputs, dt: float) -> None:
        """Walking sideways: integrate the commanded lateral position (along the heading's
        left, from the COM when the sideways walk starts), kept within
        ``walk_lateral_max_lag`` of the COM; None otherwise."""
        walking = self._walking_commanded(inp) and self.state is not GaitState.STAND
        if not walking or self._lateral_speed(inp) == 0.0:
            self._lateral_ref = None
            return
        c = float(np.dot(self._heading_left(), inp.com))
        ref = (
            c
            if self._lateral_ref is None
            else self._lateral_ref + self._ramped_lateral_speed() * dt
        )
        lag = self.params.walk_lateral_max_lag
        self._lateral_ref = min(max(ref, c - lag), c + lag)

    def _stride_period(self) -> float:
        """The time the last two footsteps took (one of each foot) [s], within half and
        twice ``walk_lateral_stride_time``, which stands in before there are two."""
        T = self.params.walk_lateral_stride_time
        if len(self.footsteps) < 3:
            return T
        return min(max(self.footsteps[-1][0] - self.footsteps[-3][0], 0.5 * T), 2.0 * T)

    def _sideways_width(self, inp: GaitInputs, swing: Foot) -> float:
        """Walking sideways, the least lateral distance of `swing`'s target from the stance
        foot [m] (0 when not walking sideways): the trailing foot comes in to the width of
        the reset stance, the lead foot goes out to it plus a stride, the ramped lateral
        speed times the stride period plus the COM's lag behind the commanded lateral
        position. The stride alone walked 0.066 m/s for 0.05: the feet landed about 1 cm
        wider each stride than sent; the lag term holds the mean speed to the command.
        """
        v_lat = self._lateral_speed(inp)
        if v_lat == 0.0 or swing is Foot.NONE:
            return 0.0
        width = abs(float(self._nominal_stance[1]))
        lead = Foot.LEFT if v_lat > 0.0 else Foot.RIGHT
        if swing is lead:
            sign = math.copysign(1.0, v_lat)
            stride = max(sign * self._ramped_lateral_speed(), 0.0) * self._stride_period()
            if self._lateral_ref is not None:
                stride += sign * (self._lateral_ref - float(np.dot(self._heading_left(), inp.com)))
            width += max(stride, 0.0)
        return width

    # ------------------------------------------------------------------ turning on the spot
    def _foot_off_heading(self, inp: GaitInputs, foot: Foot) -> float:
        """|yaw of `foot` − the walking heading| [rad]."""
        return abs(math.remainder(_yaw(inp.foot(foot).rotation) - self._heading_yaw, math.tau))

    def _turn_wanted(self, inp: GaitInputs, tin: tr.TransitionInputs) -> bool:
        """Standing, turning on the spot: a foot is more than ``turn_tolerance`` off the
        heading, both feet are down, no step is needed and the COM is at rest
        (``realign_speed``). Ends the turn when both feet face the heading."""
        if not self._turning:
            return False
        off = max(self._foot_off_heading(inp, f) for f in (Foot.LEFT, Foot.RIGHT))
        if off <= self.params.turn_tolerance:
            self._turning = False
            return False
        return (
            self.params.stepping_enabled
            and inp.left.in_contact
            and inp.right.in_contact
            and not tr.step_needed(tin)
            and _horizontal_norm(inp.com_velocity) < self.params.realign_speed
        )

    def _turn_foot(self, inp: GaitInputs) -> Foot:
        """The foot further off the heading (a tie: the one on the side of the turn)."""
        off = {f: self._foot_off_heading(inp, f) for f in (Foot.LEFT, Foot.RIGHT)}
        if abs(off[Foot.LEFT] - off[Foot.RIGHT]) > self.params.turn_tolerance:
            return max(off, key=off.__getitem__)
        turn = math.remainder(self._heading_yaw - _yaw(inp.left.rotation), math.tau)
        return Foot.LEFT if turn > 0.0 else Foot.RIGHT

    def _turn_goal(self, foot: Foot) -> FloatArray:
        """Where `foot` goes on a turn step: its place in the reset stance turned to the
        heading about the support centre where the turn started (so the robot turns on the
        spot instead of walking round its stance foot)."""
        rel = 0.5 * np.array([*self._nominal_stance, 0.0])  # left → right, half
        goal = self._turn_centre + self._heading @ (rel if foot is Foot.RIGHT else -rel)
        goal[2] = self.params.transitions.ground_height
        return np.asarray(goal, dtype=float)

    def _walk_start(self, inp: GaitInputs, tin: tr.TransitionInputs) -> bool:
        """The first step of a walk from rest: no step taken yet and S at least
        ``walk_start_lead`` ahead of the support centre along v_cmd."""
        lead = self.params.walk_start_lead
        u = _unit_xy(np.asarray(inp.cmd_vel[:2], dtype=float))
        if lead <= 0.0 or self.steps_taken > 0 or u is None:
            return False
        return float(np.dot(tin.reference_point - self._support_centre(inp), u)) >= lead

    def _stance_foot_ahead(self, inp: GaitInputs, S: FloatArray) -> bool:
        """Walking Push from a staggered stance: the stance foot's centre is more than
        ``walk_transfer_distance`` ahead of S along v_cmd (the COM must get onto it first),
        and S is between the feet (within ``step_margin`` of the hull of both soles,
        contact or not): an S behind both feet is a fall backwards, which a step must catch.
        """
        d = self.params.walk_transfer_distance
        if d <= 0.0 or self.state is not GaitState.PUSH or self.foot is Foot.NONE:
            return False
        u = _unit_xy(np.asarray(inp.cmd_vel[:2], dtype=float))
        if u is None or not self._walking_commanded(inp):
            return False
        if float(np.dot(inp.foot(self.foot.other).centre - S, u)) <= d:
            return False
        return _inside_both_soles(inp, S) >= -self.params.transitions.step_margin

    def _push_aborted(self, inp: GaitInputs, tin: tr.TransitionInputs) -> bool:
        """Push returns to Stand: not walking, no step needed, S ``abort_margin`` inside."""
        inside = _inside_both_soles(inp, tin.reference_point)
        return (
            not tr.walking(tin) and not tr.step_needed(tin) and inside >= self.params.abort_margin
        )

    def _walk_pushed_out(
        self, inp: GaitInputs, tin: tr.TransitionInputs, F: Foot, tp: FloatArray
    ) -> bool:
        """Walking Drop: the tracking point moved ``walk_pushed_out_distance`` outward (across
        the heading, away from the stance foot) from the Drop target, and F was not re-swung
        this step yet."""
        d = self.params.walk_pushed_out_distance
        target = self._planned_target
        if d <= 0.0 or self._pushed_out or target is None or not tr.walking(tin):
            return False
        return not inp.foot(F).in_contact and self._outward(F, tp - target) > d

    def _hover_landed(
        self, inp: GaitInputs, tin: tr.TransitionInputs, F: Foot, elapsed: float
    ) -> bool:
        """Walking Drop: F has hovered within ``hover_height`` of the ground for
        ``walk_hover_landing`` after its Drop spline (``drop_duration``)."""
        p = self.params
        wait = p.walk_hover_landing
        if wait <= 0.0 or not tr.walking(tin) or elapsed < p.drop_duration + wait:
            return False
        ground = p.transitions.ground_height
        return inp.foot(F).clearance(ground) <= p.transitions.hover_height

    def _pushed_outward(self, tin: tr.TransitionInputs, F: Foot) -> bool:
        """Walking, the observed push (`PushObserver`) accelerates the COM towards F's side
        across the heading by more than ``walk_push_accel`` (after a re-swing from Drop: did
        so within the last ``walk_push_hold``)."""
        limit = self.params.walk_push_accel
        if limit <= 0.0 or not tr.walking(tin):
            return False
        hold = self.params.walk_push_hold if self._pushed_out else 0.0
        return self._t_last - self._push_seen.get(F, -1e9) <= hold + 1e-9

    def _drop(self, F: Foot, t: float, target: FloatArray) -> None:
        self._plan_swing(F, t, target, -self.params.press_depth, self.params.drop_duration)
        self._enter(GaitState.DROP, F, t)

    def _land(self, inp: GaitInputs, F: Foot, t: float) -> None:
        self.realign_timeouts = 0  # a new stance: realigning may be tried again
        if self._turn_step:
            self.turn_steps += 1
            self._turn_step = False
            self._realign_target = None
        if self._realign_target is not None:
            self.realign_steps += 1
            self.realign_footsteps.append((t, F, inp.foot(F).centre.copy()))
            self._realign_target = None
        else:
            self.steps_taken += 1
            self.footsteps.append((t, F, inp.foot(F).centre.copy()))
            sent = self._planned_target  # the Drop target, or the swing's (touched down)
            error = np.full(2, np.nan) if sent is None else (inp.foot(F).centre - sent)[:2]
            self.landing_errors.append(np.asarray(error, dtype=float).copy())
        self._tie_breaker = F.other
        self._planned_target = None
        self._pushed_out = False
        # Both feet are held flat exactly at the ground: a target below it (press depth) is
        # unreachable for a loaded sole and its error would wind the joint reference up.
        for f in (Foot.LEFT, Foot.RIGHT):
            self._plans[f].hold_at(self._ground_pose(f, inp.foot(f)))
        self._enter(GaitState.SETTLE, Foot.NONE, t)
