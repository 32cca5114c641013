"""Push validation and scheduling on the step grid (properties, with a real MuJoCo model)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from balance_estimators.errors import SimError
from sim_bridge.pushes import MAX_PUSH_DURATION, MAX_PUSH_FORCE, PushScheduler
from sim_bridge.sim import MODELS_DIR

MODEL = mujoco.MjModel.from_xml_path(str(MODELS_DIR / "biped.xml"))
DT = float(MODEL.opt.timestep)

_special = st.sampled_from([math.nan, math.inf, -math.inf])
forces = st.lists(st.floats(-2e4, 2e4) | _special, min_size=3, max_size=3)
durations = st.floats(-1.0, 12.0) | st.floats(0.0, 2e-3) | _special


@settings(max_examples=200, deadline=None)
@given(force=forces, duration=durations, start=st.integers(0, 10_000))
def test_push_accepted_exactly_when_valid(force: list[float], duration: float, start: int) -> None:
    """A push is accepted iff the force is finite with |F| ≤ 10 kN and the duration is finite,
    in (0, 10] s and at least half a step; accepted pushes cover round(T/Δt) whole steps from
    the requested step, so the recorded duration and impulse are exact multiples of Δt."""
    sched = PushScheduler(MODEL)
    f = np.array(force)
    valid = (
        bool(np.all(np.isfinite(f)))
        and float(np.linalg.norm(f)) <= MAX_PUSH_FORCE
        and math.isfinite(duration)
        and 0.0 < duration <= MAX_PUSH_DURATION
        and round(duration / DT) >= 1
    )
    if not valid:
        with pytest.raises(SimError):
            sched.schedule("torso", force, (0.0, 0.0, 0.0), duration, start)
        assert sched.records == [] and sched.next_event == 2**62
        return
    rec = sched.schedule("torso", force, (0.0, 0.0, 0.0), duration, start)
    assert rec.num_steps == round(duration / DT)
    assert rec.duration == rec.num_steps * DT
    assert rec.start_step == start and rec.start_time == start * DT
    np.testing.assert_allclose(rec.impulse, f * rec.num_steps * DT)
    assert sched.next_event == start


def test_active_window_is_exact() -> None:
    """update(k) activates a push exactly for steps start … start + n − 1."""
    sched = PushScheduler(MODEL)
    sched.schedule("torso", (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), 5 * DT, 3)
    active = []
    for k in range(12):
        if sched.next_event <= k:
            sched.update(k)
        active.append(sched.active)
    assert active == [k in range(3, 8) for k in range(12)]
