"""The push observer: the horizontal COM acceleration the LIPM about the COP does not explain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_estimators.gait.push_observer import PushObserver

G = 9.81
H = 0.42
W = math.sqrt(G / H)
DT = 0.005


def lipm(t: float, push: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """COM position and velocity at time t of the LIPM ẍ = ω²(x − p) + push at height H,
    from x(0) = p + (0.03, −0.02), ẋ(0) = (0.1, 0.2): the exact solution about the shifted
    equilibrium x* = p − push / ω²."""
    eq = p - push / W**2
    x0 = p + np.array([0.03, -0.02]) - eq
    v0 = np.array([0.1, 0.2])
    x = eq + x0 * math.cosh(W * t) + v0 / W * math.sinh(W * t)
    v = x0 * W * math.sinh(W * t) + v0 * math.cosh(W * t)
    return np.array([x[0], x[1], H]), np.array([v[0], v[1], 0.0])


def observe(obs: PushObserver, push, t_end: float = 0.3):
    """Feed the LIPM of `push` to `obs` every DT; (a_ext, the lag bound) per sample.

    The bound: a_ext is exact but for the lag of the backward difference (DT / 2) and of the
    low-pass (its time constant τ) behind the LIPM's jerk ω² ẋ; 20 % on top for the
    exponential's curvature."""
    p = np.array([0.01, 0.0])
    out, bound = [], []
    for k in range(round(t_end / DT) + 1):
        c, v = lipm(k * DT, np.asarray(push, float), p)
        out.append(obs.update(k * DT, c, v, (p[0], p[1], 0.0)))
        bound.append(1.2 * (obs.time_constant + DT / 2) * W**2 * np.linalg.norm(v) + 1e-3)
    return np.array(out), np.array(bound)


def settled(tau: float) -> slice:
    """Samples after the filter has forgotten its zero start (5 τ, at least two samples)."""
    return slice(int(5 * tau / DT) + 2, None)


@pytest.mark.parametrize("tau", [0.0, 0.01])
def test_the_lipm_falling_freely_is_no_push(tau):
    """The LIPM's own fall (accelerating at up to 2.5 m/s² here) is explained by c − p: a_ext
    stays within the lag bound, at walking speeds (0.3 m/s) below 0.1 m/s² against the 3.5
    m/s² of a 10.5 N·s push on the 30 kg biped."""
    a, bound = observe(PushObserver(tau), (0.0, 0.0))
    s = settled(tau)
    assert np.all(np.linalg.norm(a[s], axis=1) <= bound[s])
    assert np.all(a[:, 2] == 0.0)


@pytest.mark.parametrize("tau", [0.0, 0.01])
@pytest.mark.parametrize("push", [(0.0, 3.5), (-2.0, 1.0)])
def test_a_constant_push_is_read_as_its_acceleration(push, tau):
    """With a constant horizontal push the observer reads the push per unit mass (to the
    same lag bound)."""
    a, bound = observe(PushObserver(tau), push)
    s = settled(tau)
    assert np.all(np.linalg.norm(a[s, :2] - np.asarray(push), axis=1) <= bound[s])


def test_without_a_cop_or_a_valid_sample_it_reads_no_push_and_keeps_its_filter():
    obs = PushObserver(0.01)
    observe(obs, (0.0, 3.5), t_end=0.1)
    t = 0.1 + DT
    c, v = lipm(t, np.array([0.0, 3.5]), np.array([0.01, 0.0]))
    assert np.all(obs.update(t, c, v, None) == 0.0)  # flight: no COP, no LIPM
    assert np.all(obs.update(t + DT, c, v * np.nan, (0.01, 0.0, 0.0)) == 0.0)
    before = obs.update(t + 2 * DT, c, v, (0.01, 0.0, 0.0))
    assert np.array_equal(obs.update(t, c, v, (0.01, 0.0, 0.0)), before)  # out of order: kept
    obs.reset()
    assert np.all(obs.external == 0.0)


@pytest.mark.parametrize(("tau", "gravity"), [(-0.01, G), (math.nan, G), (0.01, 0.0)])
def test_bad_parameters_are_refused(tau, gravity):
    with pytest.raises(ValueError, match=r"time_constant|gravity"):
        PushObserver(tau, gravity=gravity)


def flywheel(t: float, push: np.ndarray, lever: float):
    """A robot that bobs (COM height 0.42 ± 0.02 m at 2 Hz), sways and spins (centroidal
    angular momentum per unit mass k(t)) on one contact at the COP p on the ground, pushed by
    a constant horizontal `push` [m/s²] applied `lever` above the COM. The COP follows from
    centroidal dynamics: f = c̈ + g ẑ − push (per unit mass) and
    k̇ = (p − c) × f + (lever ẑ) × push. Returns (c, ċ, p, k)."""
    w = 2 * math.pi * 2.0
    c = np.array(
        [0.1 * t + 0.01 * math.sin(w * t), 0.02 * math.sin(0.5 * w * t), H + 0.02 * math.sin(w * t)]
    )
    cd = np.array(
        [
            0.1 + 0.01 * w * math.cos(w * t),
            0.01 * w * math.cos(0.5 * w * t),
            0.02 * w * math.cos(w * t),
        ]
    )
    cdd = np.array(
        [
            -0.01 * w**2 * math.sin(w * t),
            -0.005 * w**2 * math.sin(0.5 * w * t),
            -0.02 * w**2 * math.sin(w * t),
        ]
    )
    k = np.array([0.004 * math.sin(w * t), -0.003 * math.cos(w * t), 0.001 * t])
    kd = np.array([0.004 * w * math.cos(w * t), 0.003 * w * math.sin(w * t), 0.001])
    f = cdd + np.array([0.0, 0.0, G]) - np.array([push[0], push[1], 0.0])
    moment = kd - np.cross([0.0, 0.0, lever], [push[0], push[1], 0.0])
    # moment_x = (p − c)_y f_z + c_z f_y, moment_y = −c_z f_x − (p − c)_x f_z (p_z = 0)
    p = np.array(
        [c[0] - (moment[1] + c[2] * f[0]) / f[2], c[1] + (moment[0] - c[2] * f[1]) / f[2], 0.0]
    )
    return c, cd, p, k


def worst_reading_error(dt: float, push, lever: float, lipm_form: bool = False) -> float:
    """The largest |a_ext − (1 + lever / h) push| (h = c_z) over 0.5 s of `flywheel` samples
    every `dt`, after the first two (no rate before them)."""
    obs = PushObserver(0.0)
    worst = 0.0
    for i in range(round(0.5 / dt) + 1):
        c, cd, p, k = flywheel(i * dt, np.asarray(push, float), lever)
        a = obs.update(i * dt, c, cd, p, None if lipm_form else k)
        if i >= 2:
            expected = (1.0 + lever / c[2]) * np.asarray(push, float)
            worst = max(worst, float(np.linalg.norm(a[:2] - expected)))
    return worst


@pytest.mark.parametrize(
    ("push", "lever"),
    [((0.0, 0.0), 0.0), ((0.0, 3.5), 0.0), ((-2.0, 1.0), 0.0), ((0.0, 3.5), 0.2)],
)
def test_the_full_form_reads_the_push_of_a_bobbing_spinning_robot(push, lever):
    """With the angular momentum the observer inverts the centroidal dynamics exactly: on a
    robot that bobs, sways and spins it reads the push per unit mass, times (1 + d / h) for
    a push d above the COM (its moment turns the body; h the COM height), to first order in
    the sample time (backward differences: the error halves with it)."""
    coarse = worst_reading_error(1e-3, push, lever)
    fine = worst_reading_error(5e-4, push, lever)
    assert coarse < 0.05  # m/s², against pushes of 1-5
    assert fine < 0.6 * coarse + 1e-9


def test_the_lipm_form_reads_the_bobbing_and_spinning_as_a_push():
    """The LIPM form (no angular momentum given) on the same unpushed robot reads the
    angular momentum rate and the vertical acceleration as pushes of > 0.5 m/s²: the reason
    the gait passes the measured angular momentum."""
    assert worst_reading_error(1e-3, (0.0, 0.0), 0.0, lipm_form=True) > 0.5


def test_an_angular_momentum_gap_restarts_its_rate():
    """A sample without angular momentum (or a non-finite one) uses the LIPM form, and the
    next one with it has no rate yet (reads like the LIPM form there too)."""
    c, cd, p, k = flywheel(0.1, np.zeros(2), 0.0)
    full, gap = PushObserver(0.0), PushObserver(0.0)
    for i, dt in enumerate((0.0, DT, 2 * DT)):
        c, cd, p, k = flywheel(0.1 + dt, np.zeros(2), 0.0)
        full.update(0.1 + dt, c, cd, p, k)
        gap.update(0.1 + dt, c, cd, p, k * np.nan if i == 1 else k)
    lipm_only = PushObserver(0.0)
    for dt in (0.0, DT, 2 * DT):
        c, cd, p, k = flywheel(0.1 + dt, np.zeros(2), 0.0)
        lipm_only.update(0.1 + dt, c, cd, p)
    accel_z = (
        flywheel(0.1 + 2 * DT, np.zeros(2), 0.0)[1][2] - flywheel(0.1 + DT, np.zeros(2), 0.0)[1][2]
    ) / DT
    c, cd, p, k = flywheel(0.1 + 2 * DT, np.zeros(2), 0.0)
    # no rate after the gap: the full form's vertical term only, no (k̇ × ẑ) / h
    h = c[2]
    expected = lipm_only.external[:2] - accel_z * (c[:2] - p[:2]) / h
    assert np.allclose(gap.external[:2], expected, atol=1e-12)
    assert not np.allclose(gap.external[:2], full.external[:2], atol=1e-3)
