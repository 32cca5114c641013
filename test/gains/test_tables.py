"""Reproduce the thesis's optimization results: Tables 6.2, 6.3, 6.4 and Table 6.6 (Go).

Key poses: a uniform 7-point grid per joint over Table 6.1's ranges (343 poses for the
3-joint models, 49 for the 2-link IP), the 2D 5-link biped's default poses on the step
trajectories (6.3). Optima on a bound must match the thesis exactly (the optimizer's
bounded polish lands on the bound; :func:`_assert_on_bounds`). Interior optima and how
they move with the key-pose grid (measured with this code, DE + polish, seed 0):

* Table 6.2, Gω: Gω is invariant to total length, so only l2/l1 is determined (a ridge:
  DE returns l1 = .10–.16 with the same ratio). Argmax of l2/l1 at m1 = .9, c1 = 1 for grids
  of 5, 6, 7, 8, 9, 11, 13 points: 6.12, 6.18, 6.22, 6.26, 6.28, 6.32, 6.34; the thesis's
  .831/.134 = 6.20. Tolerance: ±2 % at the 7-point grid (the spread over grids 5–9).
* Table 6.3, Gω: l2/l1 argmax for grids 5–9: 4.20, 4.86, 3.10, 3.72, 4.19 -- the mean
  over a grid jumps between two local optima (the thesis warns the mean is sensitive to the
  key poses, section 6.1.7); at the 7-point grid it is 3.10, the thesis's .719/.232 = 3.10.
  Tolerance ±2 %.
* Table 6.4, Gω: l1 for grids 5–9: .1126, .1135, .115, .1181, .1413; thesis .115.
  Tolerance ±.003 (the 5–8 point spread).
"""

from __future__ import annotations

import numpy as np
import pytest

from balance_estimators.gains.evaluate import evaluate
from balance_estimators.gains.families import Family, get_family
from balance_estimators.gains.optimizer import OptimizeResult, SerialExecutor, optimize

GRID = 7


def _run(family: str, gain: str, population: int, generations: int) -> OptimizeResult:
    fam = get_family(family)
    poses = fam.key_poses("grid", GRID) if family != "biped5_2d" else None
    return optimize(fam, poses=poses, gain=gain, seed=0, max_generations=generations,
                    population=population, executor=SerialExecutor())  # fmt: skip


def _assert_on_bounds(fam: Family, x: np.ndarray, expected: dict[str, float]) -> None:
    table = fam.derived(x)
    for name, value in expected.items():
        assert table[name] == pytest.approx(value, abs=1e-12), (name, table[name], value)
        if name in fam.parameter_names:
            i = fam.parameter_names.index(name)
            assert x[i] in (fam.lower[i], fam.upper[i]), f"{name} = {x[i]!r} is not on a bound"


# thesis rows: Table 6.2 (m1/m c1/l1 l1 m2/m c2/l2 l2)
TABLE_6_2 = {
    "Gv": {"m1/m": 0.1, "c1/l1": 1, "l1": 1, "m2/m": 0.9, "c2/l2": 1, "l2": 1},
    "Gm": {"m1/m": 0.9, "c1/l1": 0.1, "l1": 0.1, "m2/m": 0.1, "c2/l2": 1, "l2": 0.1},
    "Go": {"m1/m": 0.1, "c1/l1": 0.1, "l1": 0.1, "m2/m": 0.9, "c2/l2": 1, "l2": 1},
}
TABLE_6_3 = {
    "Gv": {"m1/m": 0.45, "c1/l1": 0.1, "l1": 1, "m2/m": 0.1, "c2/l2": 1, "l2": 1},
    "Gm": {"m1/m": 0.1, "c1/l1": 0.9, "l1": 0.1, "m2/m": 0.8, "c2/l2": 1, "l2": 0.1},
    "Go": {"m1/m": 0.1, "c1/l1": 0.9, "l1": 0.1, "m2/m": 0.8, "c2/l2": 1, "l2": 1},
}
_IP3 = ("m1/m", "c1/l1", "l1", "m2/m", "c2/l2", "l2", "m3/m", "c3/l3", "l3")
TABLE_6_4 = {
    "Gv": dict(zip(_IP3, (0.1, 1, 1, 0.1, 0.1, 1, 0.8, 1, 1), strict=True)),
    "Gm": dict(zip(_IP3, (0.8, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 1, 0.1), strict=True)),
    "Go": dict(zip(_IP3, (0.1, 0.1, 1, 0.1, 0.1, 0.1, 0.8, 1, 1), strict=True)),
}


@pytest.mark.parametrize("gain", sorted(TABLE_6_2))
def test_table_6_2_two_link_ip_on_bounds(gain: str) -> None:
    """Table 6.2 (2-link IP): the Gv, Gm and Go optima sit on bounds, exactly as published."""
    res = _run("ip2", gain, population=20, generations=150)
    _assert_on_bounds(get_family("ip2"), res.parameters, TABLE_6_2[gain])


def test_table_6_2_two_link_ip_angular_velocity_interior() -> None:
    """Table 6.2, Gω: m1/m = .9, c1/l1 = 1 on bounds; l2/l1 = 6.20 ± 2 % (see module doc)."""
    res = _run("ip2", "Gw", population=20, generations=150)
    x = res.parameters
    _assert_on_bounds(get_family("ip2"), x, {"m1/m": 0.9, "c1/l1": 1.0})
    assert x[3] / x[2] == pytest.approx(0.831 / 0.134, rel=0.02)


@pytest.mark.parametrize("gain", sorted(TABLE_6_3))
def test_table_6_3_three_link_biped_on_bounds(gain: str) -> None:
    """Table 6.3 (3-link biped): Gv, Gm, Go optima on bounds, exactly as published."""
    res = _run("biped3", gain, population=20, generations=150)
    _assert_on_bounds(get_family("biped3"), res.parameters, TABLE_6_3[gain])


def test_table_6_3_three_link_biped_angular_velocity_interior() -> None:
    """Table 6.3, Gω: heavy legs (m1/m = .45, c1/l1 = .1) on bounds; l2/l1 = 3.10 ± 2 %."""
    res = _run("biped3", "Gw", population=20, generations=150)
    x = res.parameters
    _assert_on_bounds(get_family("biped3"), x, {"m1/m": 0.45, "c1/l1": 0.1})
    assert x[3] / x[2] == pytest.approx(0.719 / 0.232, rel=0.02)


@pytest.mark.parametrize("gain", sorted(TABLE_6_4))
def test_table_6_4_three_link_ip_on_bounds(gain: str) -> None:
    """Table 6.4 (3-link IP): Gv, Gm, Go optima on bounds, exactly as published."""
    res = _run("ip3", gain, population=49, generations=150)
    _assert_on_bounds(get_family("ip3"), res.parameters, TABLE_6_4[gain])


def test_table_6_4_three_link_ip_angular_velocity() -> None:
    """Table 6.4, Gω: all but l1 on bounds; l1 = .115 ± .003 (see module doc)."""
    res = _run("ip3", "Gw", population=28, generations=120)
    expected = dict(zip(_IP3, (0.8, 1, None, 0.1, 0.1, 0.1, 0.1, 1, 1), strict=True))
    _assert_on_bounds(
        get_family("ip3"), res.parameters, {k: v for k, v in expected.items() if v is not None}
    )
    assert res.parameters[2] == pytest.approx(0.115, abs=0.003)


def test_table_6_4_featherstone_improved_design_has_higher_angular_velocity_gain() -> None:
    """Featherstone's improved 3-link design [27] beats his initial one on Gω (Table 6.4)."""
    P = get_family("ip3").key_poses("grid", GRID)
    initial = evaluate("ip3", [1 / 3, 1, 0.3, 1 / 3, 1, 0.3, 0.3], P, "Gw").objective
    improved = evaluate("ip3", [0.467, 1, 0.2, 0.333, 1, 0.25, 0.35], P, "Gw").objective
    assert improved > 1.5 * initial


def test_table_6_6_five_link_biped_angular_momentum() -> None:
    """Table 6.6, angular-momentum column: every parameter on its bound as published
    (mb/m = 3/4, lb/l = 1/2, mt/ml = 1/4, lt/ll = 1/3, cb/lb = ct/lt = 3/4, cs/ls = 1/4,
    all r_i/l_i = 0)."""
    res = _run("biped5_2d", "Go", population=30, generations=60)
    expected = dict(
        zip(
            get_family("biped5_2d").parameter_names,
            (3 / 4, 1 / 2, 1 / 4, 1 / 3, 3 / 4, 3 / 4, 1 / 4, 0, 0, 0),
            strict=True,
        )
    )
    _assert_on_bounds(get_family("biped5_2d"), res.parameters, expected)


def test_interior_optimum_moves_little_with_the_grid() -> None:
    """Evidence for the Table 6.2 Gω tolerance: the best l2/l1 (m1/m = .9, c1/l1 = 1) on
    5-, 7- and 9-point grids is 6.12, 6.22, 6.28 -- within ±2 % of the thesis's 6.20."""
    fam = get_family("ip2")
    ratios = np.linspace(5.5, 7.0, 151)
    best = []
    for n in (5, 7, 9):
        P = fam.key_poses("grid", n)
        J = [evaluate(fam, [0.9, 1.0, 0.134, 0.134 * r], P, "Gw").objective for r in ratios]
        best.append(float(ratios[int(np.argmax(J))]))
    assert best == sorted(best)
    assert all(abs(b / (0.831 / 0.134) - 1) < 0.02 for b in best)


@pytest.mark.parametrize("gain", ["Gv", "Gm"])
def test_table_6_2_with_cma_es(gain: str) -> None:
    """CMA-ES (the optional method) lands on the same bound optima of Table 6.2. (For Go it
    can stop in the other corner l1 = 1, l2 = .1, a local optimum: J = 14.43 vs 15.58 on this grid.)"""
    fam = get_family("ip2")
    res = optimize(fam, poses=fam.key_poses("grid", GRID), gain=gain, method="cma", seed=0,
                   max_generations=150, population=12, executor=SerialExecutor())  # fmt: skip
    _assert_on_bounds(fam, res.parameters, TABLE_6_2[gain])
