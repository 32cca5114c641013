"""Pose-specific objectives as weighted induced norms (5.26–5.30) and aggregates (5.20)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from balance_estimators.errors import GainError
from balance_estimators.gains.evaluate import evaluate
from balance_estimators.gains.objectives import (
    aggregate_objective,
    check_weight,
    induced_norm,
    pose_objectives,
)

_mats = arrays(np.float64, (1, 2, 6), elements=st.floats(-10, 10))


@settings(max_examples=60, deadline=None)
@given(G=_mats)
def test_induced_norms_match_numpy(G: np.ndarray) -> None:
    """Induced 1-, 2-, ∞-norms (5.29) equal numpy's matrix norms."""
    for norm, ord_ in (("1", 1), ("2", 2), ("inf", np.inf)):
        assert np.isclose(induced_norm(G, norm)[0], np.linalg.norm(G[0], ord_), rtol=1e-9)  # type: ignore[arg-type]


@settings(max_examples=40, deadline=None)
@given(g=arrays(np.float64, (1, 1, 4), elements=st.floats(-10, 10)))
def test_planar_norm_duality(g: np.ndarray) -> None:
    """One-row gains: unit 1-norm input → ∞-norm of G; ∞-norm input → 1-norm (5.26)."""
    v = g[0, 0]
    assert np.isclose(induced_norm(g, "1")[0], np.max(np.abs(v)))
    assert np.isclose(induced_norm(g, "inf")[0], np.sum(np.abs(v)))
    assert np.isclose(induced_norm(g, "2")[0], np.linalg.norm(v))


def test_weighted_norm_is_max_over_weighted_unit_inputs() -> None:
    """‖W_G G W_a⁻¹‖₂ = max ‖W_G G u‖ over ‖W_a u‖ = 1 (5.30), by sampling."""
    rng = np.random.default_rng(0)
    G = rng.normal(size=(1, 2, 3))
    WG = np.diag([9.0, 1.0])
    Wa = np.diag([1.0, 2.0, 3.0])
    J = pose_objectives(G, "2", WG, Wa)[0]
    v = rng.normal(size=(200000, 3))
    u = np.linalg.solve(Wa, (v / np.linalg.norm(v, axis=1, keepdims=True)).T).T
    sampled = np.max(np.linalg.norm((WG @ G[0] @ u.T).T, axis=1))
    assert sampled <= J + 1e-12
    assert sampled > 0.999 * J


def test_aggregates() -> None:
    """mean (5.20), min and median over poses."""
    J = np.array([1.0, 2.0, 6.0])
    assert aggregate_objective(J, "mean") == 3.0
    assert aggregate_objective(J, "min") == 1.0
    assert aggregate_objective(J, "median") == 2.0


def test_non_spd_weights_raise_naming_field() -> None:
    """A non-positive-definite weight raises GainError naming the field."""
    with pytest.raises(GainError, match="output_weights"):
        check_weight(np.diag([1.0, -1.0]), 2, "output_weights")
    with pytest.raises(GainError, match="input_weights"):
        evaluate("biped5_3d", gain="Go:xy", weights=(None, np.ones((6, 6))))
    with pytest.raises(GainError, match="output_weights"):
        evaluate("biped5_3d", gain="Go:xy", weights=(np.eye(3), None))


def test_bad_inputs_raise_naming_field() -> None:
    """Unknown family, wrong pose dimension, bad norm or aggregate raise GainError."""
    with pytest.raises(GainError, match="family"):
        evaluate("hexapod")
    with pytest.raises(GainError, match="poses"):
        evaluate("biped5_3d", poses=np.zeros((3, 4)))
    with pytest.raises(GainError, match="norm"):
        evaluate("ip2", norm="3")
    with pytest.raises(GainError, match="aggregate"):
        evaluate("ip2", aggregate="max")
    with pytest.raises(GainError, match="parameters"):
        evaluate("ip2", parameters=[0.5, 0.5])


def test_singular_pose_gives_inf_objective_and_flag() -> None:
    """A pose with |c| = 0 makes the Gω objective inf with a flag, never an exception."""
    res = evaluate("ip2", [0.5, 1.0, 0.5, 1.0], np.array([[0.0, np.pi], [0.1, 0.2]]), "Gw")
    assert res.any_singular and res.singular.tolist() == [True, False]
    assert np.isinf(res.objective) and np.isfinite(res.per_pose[1])


def test_gains_invariant_to_mass_and_length_scaling() -> None:
    """Angular gains are invariant to total length; all gains to total mass (section 5.3)."""
    from balance_estimators.gains.families import Biped5Planar

    class Scaled(Biped5Planar):
        mass = 80.0
        length = 1.3

    P = Biped5Planar().default_poses()[:20]
    for gain in ("Go", "Gw"):
        a = evaluate(Biped5Planar(), None, P, gain).per_pose
        b = evaluate(Scaled(), None, P, gain).per_pose
        np.testing.assert_allclose(a, b, rtol=1e-10)
    a = evaluate(Biped5Planar(), None, P, "Gv").per_pose
    b = evaluate(Scaled(), None, P, "Gv").per_pose
    np.testing.assert_allclose(b, a * 1.3 / 2.0, rtol=1e-10)  # Gv has units of length


def test_min_and_median_skip_a_singular_pose_mean_does_not() -> None:
    """As documented: a singular pose counts as inf, so one singular pose of three makes
    the mean inf but leaves min and median finite (the other poses' min / middle value)."""
    P = np.array([[0.0, np.pi], [0.1, 0.2], [0.2, 0.3]])
    x = [0.5, 1.0, 0.5, 1.0]
    per_pose = evaluate("ip2", x, P, "Gw").per_pose
    assert np.isinf(per_pose[0]) and np.all(np.isfinite(per_pose[1:]))
    assert np.isinf(evaluate("ip2", x, P, "Gw", aggregate="mean").objective)
    assert evaluate("ip2", x, P, "Gw", aggregate="min").objective == per_pose[1:].min()
    assert evaluate("ip2", x, P, "Gw", aggregate="median").objective == per_pose[1:].max()
    assert np.isinf(evaluate("ip2", x, P[:1], "Gw", aggregate="min").objective)


def test_spatial_impulse_gain_units() -> None:
    """Units of Gh(ι) (spatial.py): the k rows (−Go) are dimensionless -- unchanged when
    every length is scaled -- and the l rows are 1/m -- divided by the scale."""
    from balance_estimators.gains.families import Biped5Planar

    class Scaled(Biped5Planar):
        length = 2.0 * 1.7

    P = Biped5Planar().default_poses()[:10]
    k0, k1 = (evaluate(f, None, P, "Gk_iota").gains for f in (Biped5Planar(), Scaled()))
    l0, l1 = (evaluate(f, None, P, "Gl_iota").gains for f in (Biped5Planar(), Scaled()))
    np.testing.assert_allclose(k1, k0, rtol=1e-10)
    np.testing.assert_allclose(l1, l0 / 1.7, rtol=1e-10)
    np.testing.assert_allclose(k0, -evaluate(Biped5Planar(), None, P, "Go").gains, rtol=1e-10)
