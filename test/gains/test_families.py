"""Mechanism families: physical parameter ranges and the ip3 mass projection (section 6.1)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from balance_estimators.errors import GainError
from balance_estimators.gains.evaluate import evaluate
from balance_estimators.gains.families import EPS, Family, get_family

_B5 = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0, 0.0, 0.0]


def _with(x: list[float], i: int, value: float) -> list[float]:
    y = list(x)
    y[i] = value
    return y


@pytest.mark.parametrize(
    ("family", "x", "name"),
    [
        ("ip2", [1.2, 1, 1, 1], "m1/m"),  # m2 = -0.2
        ("ip2", [1.0, 1, 1, 1], "m1/m"),  # m2 = 0: was a LinAlgError
        ("ip2", [0.0, 1, 1, 1], "m1/m"),
        ("ip2", [0.5, 1, 1, 0.0], "l2"),  # zero length: was a LinAlgError
        ("ip2", [0.5, 1, -0.3, 1], "l1"),
        ("ip2", [0.5, 0.0, 1, 1], "c1/l1"),  # m1 on the contact: H singular at q2 = 0
        ("ip3", [0.6, 1, 0.3, 0.6, 1, 0.3, 0.3], "m3/m"),  # m3 = -0.2 (was projected)
        ("ip3", [0.3, 1, 0.3, 0.3, 1, 0.3, 0.0], "l3"),
        ("biped3", [0.6, 0.5, 0.5, 0.5], "m1/m"),  # body mass 1 - 2 m1 = -0.2
        ("biped3", [0.25, 1.0, 0.5, 0.5], "c1/l1"),  # swing leg mass on the hip
        ("biped5_2d", _with(_B5, 0, 1.5), "mb/m"),  # leg mass (m - mb)/2 < 0
        ("biped5_2d", _with(_B5, 3, 1.0), "lt/ll"),  # shank length 0
        ("biped5_2d", _with(_B5, 4, 0.0), "cb/lb"),  # body COM on the hip, rb = 0
        ("biped5_3d", _with(_B5, 2, -0.1), "mt/ml"),
        ("biped5_3d", _with(_B5, 8, -0.2), "rt/lt"),
    ],
)  # fmt: skip
def test_unphysical_parameters_raise_naming_the_parameter(
    family: str, x: list[float], name: str
) -> None:
    """A design whose derived masses or lengths are not positive (or that puts a COM where
    the joint-space inertia is singular) raises GainError naming the parameter and the
    expected range, for every gain -- not silent numbers or a LinAlgError."""
    for gain in ("Go", "Gv"):
        with pytest.raises(GainError, match=rf"^parameters: .*{name}.*expected") as err:
            evaluate(family, x, None, gain)
        assert "\n" not in str(err.value)


def test_defaults_are_physical(family: Family) -> None:
    """Every built-in family's default box and nominal design pass the physical checks."""
    family.check_box(family.lower, family.upper)
    np.testing.assert_array_equal(family.check_parameters(family.nominal), family.nominal)
    assert len(family.limits) == family.n_parameters


def test_ip3_default_repair_is_the_section_6_1_projection() -> None:
    """Without a box, (m1, m2) move equally onto m1 + m2 = 1 − ε, clamped at m_i = ε."""
    fam = get_family("ip3")
    x = fam.nominal.copy()
    for (m1, m2), expected in [
        ((0.7, 0.4), (0.6, 0.3)),
        ((0.8, 0.8), (0.45, 0.45)),
        ((0.3, 0.3), (0.3, 0.3)),  # feasible: unchanged
        ((0.95, 0.12), (0.8, 0.1)),  # m2 would drop below ε
    ]:
        x[[0, 3]] = m1, m2
        np.testing.assert_allclose(fam.repair(x)[[0, 3]], expected, rtol=0, atol=1e-15)


@settings(max_examples=80, deadline=None)
@given(
    lo=st.tuples(st.floats(0.05, 0.45), st.floats(0.05, 0.45)),
    width=st.tuples(st.floats(0.0, 0.6), st.floats(0.0, 0.6)),
    u=st.tuples(st.floats(0, 1), st.floats(0, 1)),
)
def test_ip3_repair_stays_in_the_box(
    lo: tuple[float, float], width: tuple[float, float], u: tuple[float, float]
) -> None:
    """repair(x, lower, upper) is the nearest point of the box with m1 + m2 ≤ 1 − ε: it
    never leaves the box (a fixed parameter, min = max, never moves) and is idempotent."""
    fam = get_family("ip3")
    lower, upper = fam.lower.copy(), fam.upper.copy()
    lower[[0, 3]] = lo
    upper[[0, 3]] = np.add(lo, width)
    x = fam.nominal.copy()
    x[[0, 3]] = lower[[0, 3]] + np.multiply(u, width)
    z = fam.repair(x, lower, upper)
    assert np.all(z >= lower) and np.all(z <= upper)
    assert z[0] + z[3] <= 1 - EPS + 1e-12
    np.testing.assert_array_equal(np.delete(z, [0, 3]), np.delete(x, [0, 3]))
    for i in (0, 3):
        if lower[i] == upper[i]:
            assert z[i] == lower[i]
    np.testing.assert_allclose(fam.repair(z, lower, upper), z, rtol=0, atol=1e-15)
    # nearest: no feasible point of a fine grid of the box is closer
    g1, g2 = np.meshgrid(np.linspace(lower[0], upper[0], 121), np.linspace(lower[3], upper[3], 121))
    ok = g1 + g2 <= 1 - EPS
    d = np.hypot(g1 - x[0], g2 - x[3])[ok]
    assert np.hypot(z[0] - x[0], z[3] - x[3]) <= d.min() + 1e-12


def test_ip3_box_without_a_feasible_design_raises() -> None:
    """A box whose minima already leave m3 < ε has no feasible design: repair and the box
    check raise GainError naming m1/m, m2/m and the constraint."""
    fam = get_family("ip3")
    lower, upper = fam.lower.copy(), fam.upper.copy()
    lower[[0, 3]] = 0.5
    with pytest.raises(GainError, match=r"m3/m = 1 − m1/m − m2/m ≥ ε.*min m1/m \+ min m2/m = 1"):
        fam.check_box(lower, upper)
    with pytest.raises(GainError, match="m1/m"):
        fam.repair(fam.nominal, lower, upper)
