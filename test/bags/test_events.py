"""Push, foot and fall events on synthetic recordings (analytic cases)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from balance_estimators.bags.events import (
    LIFTOFF_CLEARANCE,
    detect_fall,
    foot_events,
    pushes_from_momentum,
    pushes_from_samples,
)
from balance_estimators.bags.recording import PushSamples, Recording

MS = 1_000_000


def _recording(
    n: int,
    *,
    contact: np.ndarray | None = None,
    force: np.ndarray | None = None,
    z: np.ndarray | None = None,
) -> Recording:
    """A 1 kHz recording of two feet with given contact flags, foot forces, base heights."""
    nf = 2
    return Recording(
        path=Path("synthetic"),
        stamps_ns=np.arange(n, dtype=np.int64) * MS,
        joint_names=(),
        joint_positions=np.zeros((n, 0)),
        joint_velocities=np.zeros((n, 0)),
        base_position=np.column_stack(
            [np.zeros(n), np.zeros(n), z if z is not None else np.ones(n)]
        ),
        base_orientation=np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)),
        base_linear_velocity=np.zeros((n, 3)),
        base_angular_velocity=np.zeros((n, 3)),
        foot_names=("left_foot", "right_foot"),
        in_contact=contact if contact is not None else np.ones((n, nf), dtype=bool),
        contact_force=force if force is not None else np.zeros((n, nf, 3)),
        contact_torque=np.zeros((n, nf, 3)),
        cop=np.zeros((n, nf, 3)),
        pushes=None,
    )


def test_push_samples_hold_each_force_until_the_next_sample() -> None:
    """Samples F=(10, 5, 0) at 1.0 s and 0 at 1.2 s: one push of 0.2 s, J = (2, 1, 0) N·s."""
    stamps = np.array([1000, 1200, 3000, 3100], dtype=np.int64) * MS
    force = np.array([[10.0, 5.0, 0.0], [0, 0, 0], [0.0, -3.0, 0.0], [0, 0, 0]])
    a, b = pushes_from_samples(PushSamples(stamps, force, np.zeros_like(force)))
    np.testing.assert_allclose(a.impulse, [2.0, 1.0, 0.0])
    assert a.duration == pytest.approx(0.2) and a.source == "sim"
    assert b.direction_deg == pytest.approx(-90.0) and b.horizontal_impulse == pytest.approx(0.3)


def test_momentum_balance_recovers_an_unexplained_force() -> None:
    """Static robot (contacts carry m g) whose COM gains 0.1 m/s in x over 50 ms with no
    contact force to explain it: a 20 N push of 1 N·s (m = 10 kg)."""
    n, m = 400, 10.0
    force = np.zeros((n, 2, 3))
    force[:, :, 2] = m * 9.81 / 2
    v = np.zeros((n, 3))
    ramp = np.arange(n) - 100
    v[:, 0] = np.clip(ramp, 0, 50) * (0.1 / 50)
    (push,) = pushes_from_momentum(_recording(n, force=force), m, v)
    assert push.source == "momentum"
    assert push.horizontal_impulse == pytest.approx(1.0, rel=1e-9)
    assert push.direction_deg == pytest.approx(0.0)
    assert push.start_ns == 100 * MS and push.end_ns == 150 * MS


def test_a_repeated_stamp_inside_a_push_does_not_lose_it() -> None:
    """The same push with one state recorded twice (same stamp, same values) in the middle
    of it: still found, with the same 1 N·s (a 0 s interval adds nothing; was NaN)."""
    n, m = 400, 10.0
    force = np.zeros((n, 2, 3))
    force[:, :, 2] = m * 9.81 / 2
    v = np.zeros((n, 3))
    v[:, 0] = np.clip(np.arange(n) - 100, 0, 50) * (0.1 / 50)
    rec = _recording(n, force=force)
    k = 120  # state 120 again right after itself
    rows = np.r_[np.arange(k + 1), k, np.arange(k + 1, n)]
    rec = dataclasses.replace(
        rec,
        stamps_ns=rec.stamps_ns[rows],
        base_position=rec.base_position[rows],
        base_orientation=rec.base_orientation[rows],
        base_linear_velocity=rec.base_linear_velocity[rows],
        base_angular_velocity=rec.base_angular_velocity[rows],
        joint_positions=rec.joint_positions[rows],
        joint_velocities=rec.joint_velocities[rows],
        in_contact=rec.in_contact[rows],
        contact_force=rec.contact_force[rows],
        contact_torque=rec.contact_torque[rows],
        cop=rec.cop[rows],
    )
    (push,) = pushes_from_momentum(rec, m, v[rows])
    assert push.horizontal_impulse == pytest.approx(1.0, rel=1e-9)
    assert push.start_ns == 100 * MS and push.end_ns == 150 * MS


def test_contact_chatter_is_not_a_step() -> None:
    """Lift-offs shorter than the debounce are ignored; a held lift-off and touchdown count."""
    n = 500
    contact = np.ones((n, 2), dtype=bool)
    contact[100:105, 0] = False  # 5 ms chatter
    contact[200:300, 1] = False  # a 100 ms step of the right foot
    events = foot_events(_recording(n, contact=contact))
    assert [(e.foot, e.kind, e.index) for e in events] == [
        ("right_foot", "liftoff", 200),
        ("right_foot", "touchdown", 300),
    ]


def _lost_contact(n: int = 600) -> np.ndarray:
    """Contact flags of two feet, the right foot's lost from 200 ms to 400 ms."""
    contact = np.ones((n, 2), dtype=bool)
    contact[200:400, 1] = False
    return contact


def test_an_unloaded_foot_that_stays_down_is_no_lift_off() -> None:
    """The right foot's contact flag drops for 200 ms (a leaning robot's unloaded foot) but
    its sole rises 3 mm at most: no lift-off with the sole heights (the flags alone made it
    one, and still do without the heights or with min_clearance 0); a foot whose sole rises
    5 cm in the same interval lifts off and touches down at the contact changes."""
    n = 600
    rec = _recording(n, contact=_lost_contact(n))
    hover = np.zeros((n, 2))
    hover[200:400, 1] = 0.003 * np.sin(np.linspace(0.0, np.pi, 200))
    step = np.zeros((n, 2))
    step[200:400, 1] = 0.05 * np.sin(np.linspace(0.0, np.pi, 200))
    flags_only = [("right_foot", "liftoff", 200), ("right_foot", "touchdown", 400)]

    def seen(
        height: np.ndarray | None = None, clearance: float = LIFTOFF_CLEARANCE
    ) -> list[tuple[str, str, int]]:
        events = foot_events(rec, sole_height=height, min_clearance=clearance)
        return [(e.foot, e.kind, e.index) for e in events]

    assert LIFTOFF_CLEARANCE == 0.01
    assert seen() == flags_only
    assert seen(hover) == []
    assert seen(hover, 0.0) == flags_only
    assert seen(step) == flags_only
    assert seen(hover, 0.002) == flags_only  # 3 mm ≥ 2 mm


def test_clearance_is_counted_from_the_height_in_contact() -> None:
    """The rise is measured from the sole's height at the last state in contact, not from
    z = 0: a foot standing at 2 cm (a step, or odometry with another origin) that hovers
    3 mm higher is no lift-off; one that rises 1 cm from there is, even after hovering first
    (the lift-off keeps the stamp of the contact loss); unknown heights (NaN) leave the
    decision to the contact flags."""
    n = 600
    rec = _recording(n, contact=_lost_contact(n))
    height = np.full((n, 2), 0.02)
    height[200:400, 1] += 0.003
    assert foot_events(rec, sole_height=height) == []
    height[330:380, 1] = 0.02 + 0.0105  # hovers 130 ms, then lifts
    (lift, land) = foot_events(rec, sole_height=height)
    assert (lift.kind, lift.index, land.kind, land.index) == ("liftoff", 200, "touchdown", 400)
    assert len(foot_events(rec, sole_height=np.full((n, 2), np.nan))) == 2


def test_a_lift_off_at_the_end_of_the_bag_needs_the_clearance_too() -> None:
    """Contact lost 100 ms before the end of the bag: a lift-off if the sole has risen 1 cm
    by then, else not (and no touchdown either way)."""
    n = 300
    contact = np.ones((n, 2), dtype=bool)
    contact[200:, 0] = False
    rec = _recording(n, contact=contact)
    height = np.zeros((n, 2))
    height[200:, 0] = np.linspace(0.0, 0.004, 100)
    assert foot_events(rec, sole_height=height) == []
    height[200:, 0] = np.linspace(0.0, 0.02, 100)
    assert [(e.kind, e.index) for e in foot_events(rec, sole_height=height)] == [("liftoff", 200)]


def test_fall_is_the_first_state_below_the_height_fraction() -> None:
    """Base height falling linearly from 1 m: first state below 0.6 m is the fall."""
    z = np.linspace(1.0, 0.2, 81)
    assert detect_fall(_recording(81, z=z), height_fraction=0.6) == 41
    assert detect_fall(_recording(10)) is None


def test_no_fall_is_read_from_odometry_that_starts_at_the_ground() -> None:
    """Odometry with its origin at the start pose (z from 0): a dip of 1 mm is no fall."""
    z = np.r_[0.0, np.full(9, -0.001)]
    assert detect_fall(_recording(10, z=z)) is None
