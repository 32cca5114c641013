"""Events in a recorded run: pushes, foot lift-offs and touchdowns, falls.

Pushes come from the simulator's ground truth (``/sim/push``) when the bag has it. Without
it they are found from the momentum balance of the whole robot (Newton's second law for the
total linear momentum ``p = m v_C``)::

    F_ext[k] = (p[k] − p[k−1]) / Δt − m g − Σ_feet F_contact[k]            [N]

i.e. the external force that the measured contact forces do not explain; a push is a run
where its horizontal part exceeds a threshold. The recorded contact wrench of a state is the
one that acted over the preceding step (what the simulator reports), matching the
backward difference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from balance_estimators.bags.recording import PushSamples, Recording

__all__ = [
    "LIFTOFF_CLEARANCE",
    "FootEvent",
    "PushEvent",
    "detect_fall",
    "foot_events",
    "pushes_from_momentum",
    "pushes_from_samples",
]

FloatArray = NDArray[np.float64]
GRAVITY = np.array([0.0, 0.0, -9.81])
LIFTOFF_CLEARANCE = 0.01
"""Rise of a foot's lowest sole point, m, that makes a contact loss a lift-off
(:func:`foot_events`). Measured on the sample and demo bags (lowest sole corner from the
recorded joint states and odometry, above its height at the last state in contact): feet
that only unloaded (the gait took no step) rose at most 6.9 mm (a leaning robot's unloaded
foot hovering 0.1–0.44 s), 8.3 mm (a stance foot bouncing during a recovery step), 10.4 mm
(a trailing foot hopping while the robot settled after a 15 N·s step); every step of the
gait rose at least 12.8 mm (a step of a falling walk; walking and recovery steps 21–160 mm,
most of them ≥ 29 mm). Over the 26 pushes of the gait bags (committed, regenerated, demo)
the analysis' step / no step and stepping foot equal the gait's footsteps for any clearance
from 7 to 20 mm (9 of 26 differ with the contact flags alone, 1 at 5 mm, 2 at 25 mm)."""


@dataclass(frozen=True)
class PushEvent:
    """One push: when, how hard and which way (world frame).

    Attributes:
        start_ns, end_ns: first and last stamp of the push, ns.
        impulse: ∫ F dt over the push, N·s (3,).
        peak_force: largest applied force sample, N (3,).
        source: ``"sim"`` (recorded ground truth) or ``"momentum"`` (estimated).
    """

    start_ns: int
    end_ns: int
    impulse: FloatArray
    peak_force: FloatArray
    source: str

    @property
    def duration(self) -> float:
        """Push duration, s."""
        return (self.end_ns - self.start_ns) * 1e-9

    @property
    def horizontal_impulse(self) -> float:
        """|(J_x, J_y)|, N·s."""
        return float(math.hypot(self.impulse[0], self.impulse[1]))

    @property
    def direction_deg(self) -> float:
        """Heading of the horizontal impulse, degrees from +x towards +y, in (−180, 180]."""
        return float(math.degrees(math.atan2(self.impulse[1], self.impulse[0])))


@dataclass(frozen=True)
class FootEvent:
    """A debounced contact change of one foot: ``kind`` is ``"liftoff"`` or ``"touchdown"``."""

    foot: str
    kind: str
    index: int
    stamp_ns: int


def pushes_from_samples(samples: PushSamples, *, min_force: float = 1e-6) -> list[PushEvent]:
    """Pushes from the simulator's applied-force samples (piecewise constant force).

    A push is a maximal run of samples with |F| > ``min_force``; each sample's force is
    held until the next sample (the simulator publishes a zero sample when a push ends), so
    ``J = Σ F_k (t_{k+1} − t_k)``; the last sample of a bag without a terminating zero is
    held for the median sample spacing.
    """
    stamps = samples.stamps_ns
    if stamps.size == 0:
        return []
    active = np.linalg.norm(samples.force, axis=1) > min_force
    spacing = np.diff(stamps)
    default_dt = float(np.median(spacing)) if spacing.size else 0.0
    hold = np.append(spacing.astype(float), default_dt) * 1e-9
    events: list[PushEvent] = []
    k = 0
    n = stamps.size
    while k < n:
        if not active[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and active[j + 1]:
            j += 1
        run = slice(k, j + 1)
        impulse = (samples.force[run] * hold[run, None]).sum(axis=0)
        peak = samples.force[run][int(np.argmax(np.linalg.norm(samples.force[run], axis=1)))]
        end = int(stamps[j + 1]) if j + 1 < n else int(stamps[j] + default_dt)
        events.append(PushEvent(int(stamps[k]), end, impulse, peak.copy(), "sim"))
        k = j + 1
    return events


def pushes_from_momentum(
    rec: Recording,
    mass: float,
    com_velocity: FloatArray,
    *,
    threshold: float | None = None,
    min_impulse: float = 1.0,
    merge_gap: float = 0.02,
) -> list[PushEvent]:
    """Pushes found from the unexplained external force (module docstring), no ground truth.

    Args:
        rec: the recording (contact forces, stamps).
        mass: total mass, kg.
        com_velocity: v_C per state, m/s (N, 3).
        threshold: horizontal force that counts as a push, N (default 0.1 m g).
        min_impulse: discard runs with a smaller horizontal impulse, N·s.
        merge_gap: merge runs separated by less than this, s.
    """
    n = len(rec)
    if n < 3:
        return []
    thr = 0.1 * mass * 9.81 if threshold is None else threshold
    dt = np.diff(rec.stamps_ns).astype(float) * 1e-9
    dt[dt <= 0] = np.nan
    dp = np.diff(mass * com_velocity, axis=0) / dt[:, None]
    contact = rec.contact_force[1:].sum(axis=1)
    f_ext = dp - mass * GRAVITY - contact
    f_ext = np.nan_to_num(f_ext)
    active = np.hypot(f_ext[:, 0], f_ext[:, 1]) > thr
    stamps = rec.stamps_ns[1:]
    events: list[PushEvent] = []
    k = 0
    m = active.size
    gap_ns = merge_gap * 1e9
    while k < m:
        if not active[k]:
            k += 1
            continue
        j = k
        while True:
            nxt = j + 1
            while nxt < m and not active[nxt] and stamps[nxt] - stamps[j] < gap_ns:
                nxt += 1
            if nxt < m and active[nxt]:
                j = nxt
                continue
            break
        run = slice(k, j + 1)
        impulse = (f_ext[run] * np.nan_to_num(dt[run, None])).sum(axis=0)  # repeated stamps: 0
        if math.hypot(impulse[0], impulse[1]) >= min_impulse:
            peak = f_ext[run][int(np.argmax(np.linalg.norm(f_ext[run], axis=1)))]
            start = int(rec.stamps_ns[k])  # the force acted over [t_k, t_{k+1}]
            events.append(PushEvent(start, int(stamps[j]), impulse, peak.copy(), "momentum"))
        k = j + 1
    return events


def foot_events(
    rec: Recording,
    *,
    debounce: float = 0.02,
    sole_height: FloatArray | None = None,
    min_clearance: float = LIFTOFF_CLEARANCE,
) -> list[FootEvent]:
    """Lift-offs and touchdowns of every foot, in time order.

    A change counts only if the new contact state then holds for ``debounce`` seconds (or
    until the end of the bag), so contact chatter is not a step.

    The contact flag alone (``/foot_contacts``: normal force above the sensor's threshold,
    1 N in the simulator) also drops when an unloaded foot tips up or hovers on the ground
    while the robot leans away from it — for hundreds of ms, without a step. With
    ``sole_height`` (the lowest sole point's height per state and foot, m, (N, nf); NaN where
    unknown), a lift-off counts only if, before the foot's next touchdown (or the end of the
    bag), that height rises at least ``min_clearance`` above its value at the last state in
    contact: the foot left the ground. A rejected lift-off and its touchdown are both
    dropped (the foot stayed down). The event keeps the stamp of the contact loss. Without
    ``sole_height``, with ``min_clearance`` ≤ 0, or where the heights are NaN, the contact
    flags alone decide.
    """
    events: list[FootEvent] = []
    stamps = rec.stamps_ns
    hold_ns = debounce * 1e9
    check = sole_height is not None and min_clearance > 0.0
    for f, name in enumerate(rec.foot_names):
        contact = rec.in_contact[:, f]
        state = bool(contact[0]) if contact.size else False
        changes: list[FootEvent] = []
        k = 1
        n = contact.size
        while k < n:
            if bool(contact[k]) == state:
                k += 1
                continue
            j = k
            while j < n and bool(contact[j]) != state and stamps[j] - stamps[k] < hold_ns:
                j += 1
            if j >= n or bool(contact[j]) != state:
                state = not state
                kind = "touchdown" if state else "liftoff"
                changes.append(FootEvent(name, kind, k, int(stamps[k])))
                k = j
            else:
                k = j
        if check:
            assert sole_height is not None
            changes = _cleared(changes, sole_height[:, f], n, min_clearance)
        events += changes
    events.sort(key=lambda e: (e.stamp_ns, e.foot))
    return events


def _cleared(
    changes: list[FootEvent], height: FloatArray, n: int, min_clearance: float
) -> list[FootEvent]:
    """One foot's debounced contact changes without the lift-offs (and their touchdowns)
    after which its sole never rose ``min_clearance`` above its height in contact."""
    kept: list[FootEvent] = []
    i = 0
    while i < len(changes):
        event = changes[i]
        if event.kind != "liftoff":
            kept.append(event)
            i += 1
            continue
        land = changes[i + 1] if i + 1 < len(changes) else None
        end = land.index if land is not None else n
        before = float(height[max(event.index - 1, 0)])
        span = height[event.index : end]  # NaN where not computed (a short re-contact)
        peak = float(np.nanmax(span)) if np.any(np.isfinite(span)) else math.nan
        if not (math.isfinite(before) and math.isfinite(peak)) or peak - before >= min_clearance:
            kept.append(event)
            i += 1
        else:
            i += 2  # the foot stayed down: neither the lift-off nor the touchdown
    return kept


def detect_fall(rec: Recording, *, height_fraction: float = 0.6) -> int | None:
    """Index of the first state whose base height is below ``height_fraction`` of the first
    state's (the pelvis has dropped: a fall), or None (also when the first height is not
    above the ground, z ≤ 0: odometry whose origin is not on the ground cannot tell)."""
    z = rec.base_position[:, 2]
    if z.size == 0 or not z[0] > 0.0:
        return None
    below = np.flatnonzero(z < height_fraction * z[0])
    return int(below[0]) if below.size else None
