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
