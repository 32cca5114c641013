"""Table 5.1: the generalized gain G = S_G Gh S_a⁻¹ (5.18) reproduces every named gain."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from balance_estimators.errors import GainError
from balance_estimators.gains._linalg import skew
from balance_estimators.gains.families import Family, get_family
from balance_estimators.gains.generalized import GAIN_NAMES, generalized_gain, parse_gain
from balance_estimators.gains.momentum import momentum_gains
from balance_estimators.gains.spatial import spatial_gains
from balance_estimators.gains.velocity import velocity_gains

Design = Callable[[Family, np.random.Generator], np.ndarray]


def _gain(family: Family, x: np.ndarray, poses: np.ndarray, name: str) -> np.ndarray:
    return generalized_gain(family.hbar(x, poses), parse_gain(name, family.planar)).G


def test_table_5_1_rows_equal_direct_formulas(family: Family, random_design: Design) -> None:
    """Gv, Gω (5.4), Gm, Go (5.8–5.9), Gh (5.14), Gg/Gk/Gl (5.11–5.13) from Table 5.1."""
    rng = np.random.default_rng(3)
    x = random_design(family, rng)
    P = family.key_poses("lhs", 8, seed=1)
    hb = family.hbar(x, P)
    vg, mg, sg = velocity_gains(hb), momentum_gains(hb), spatial_gains(hb)
    np.testing.assert_allclose(_gain(family, x, P, "Gv"), vg.Gv, atol=1e-12)
    np.testing.assert_allclose(_gain(family, x, P, "Gw"), vg.Gw, atol=1e-12)
    np.testing.assert_allclose(_gain(family, x, P, "Gm"), mg.Gm, atol=1e-9)
    np.testing.assert_allclose(_gain(family, x, P, "Go"), mg.Go, atol=1e-9)
    np.testing.assert_allclose(_gain(family, x, P, "Gh"), sg.velocity, atol=1e-12)
    np.testing.assert_allclose(_gain(family, x, P, "Gh_iota"), sg.impulse, atol=1e-9)
    vert = 4 if family.planar else 5
    np.testing.assert_allclose(_gain(family, x, P, "Gg"), hb.H0a[:, vert - 3 : vert - 2] / hb.mass)
    Gl = _gain(family, x, P, "Gl")
    Gk = _gain(family, x, P, "Gk")
    if not family.planar:
        np.testing.assert_allclose(Gl, hb.H0a, atol=1e-12)  # Gla(Δq̇a) = H̄0a (5.13)
        ct = skew(hb.c).transpose(0, 2, 1)
        np.testing.assert_allclose(Gk, ct @ hb.H0a, atol=1e-12)  # Gka = c̃ᵀ H̄0a (5.13)
        # (5.11): Gk = −m|c|² Gω and Gl = m [Gv; Gg]
        c2 = np.einsum("ni,ni->n", hb.c, hb.c)[:, None, None]
        np.testing.assert_allclose(Gk, -hb.mass * c2 * vg.Gw, atol=1e-9)
        Gg = _gain(family, x, P, "Gg")
        np.testing.assert_allclose(Gl, hb.mass * np.concatenate([vg.Gv, Gg], axis=1), atol=1e-9)
        # (5.12): Gk(ι) = −Go, Gl(ι) = [Gm; Gg(ι)]
        np.testing.assert_allclose(_gain(family, x, P, "Gk_iota"), -mg.Go, atol=1e-9)
        Gl_i = np.concatenate([mg.Gm, _gain(family, x, P, "Gg_iota")], axis=1)
        np.testing.assert_allclose(_gain(family, x, P, "Gl_iota"), Gl_i, atol=1e-9)


def test_momentum_gain_is_velocity_gain_times_inverse_haa(
    family: Family, random_design: Design
) -> None:
    """Gma = m Gva H̄aa⁻¹ (5.8) and Goa = m|c|² Gωa H̄aa⁻¹ (5.9): only scaling differs."""
    rng = np.random.default_rng(4)
    x = random_design(family, rng)
    P = family.key_poses("lhs", 8, seed=2)
    hb = family.hbar(x, P)
    vg, mg = velocity_gains(hb), momentum_gains(hb)
    inv = np.linalg.inv(hb.Haa)
    c2 = np.einsum("ni,ni->n", hb.c, hb.c)[:, None, None]
    np.testing.assert_allclose(mg.Gm, hb.mass * vg.Gv @ inv, atol=1e-9)
    np.testing.assert_allclose(mg.Go, hb.mass * c2 * vg.Gw @ inv, atol=1e-9)


def test_every_gain_name_parses_for_2d_and_3d() -> None:
    """Every row of Table 5.1 (plus Gg, Gk, Gl) is available in 2D and 3D."""
    for planar in (True, False):
        for name in GAIN_NAMES:
            spec = parse_gain(name, planar)
            assert spec.rows


def test_direction_suffix_selects_horizontal_rows() -> None:
    """ "Go:xy" keeps the horizontal angular rows (about x, y), as optimized in section 6.3."""
    fam = get_family("biped5_3d")
    P = fam.key_poses("lhs", 4)
    full = _gain(fam, fam.nominal, P, "Go")
    np.testing.assert_allclose(_gain(fam, fam.nominal, P, "Go:xy"), full[:, :2])
    np.testing.assert_allclose(_gain(fam, fam.nominal, P, "Go:y"), full[:, 1:2])


@pytest.mark.parametrize("gain", ["Gq", "Go:q", "Gv:z", "Gh:x"])
def test_bad_gain_names_raise(gain: str) -> None:
    """Unknown gains or directions raise GainError naming the gain."""
    with pytest.raises(GainError, match="gain"):
        parse_gain(gain, planar=False)


def test_angular_velocity_gain_singular_at_contact() -> None:
    """|c| = 0 gives Gω = inf with the singular flag (eq. 2.11), not an exception."""
    fam = get_family("ip2")
    # m1 = m2 = 1/2 at 0.5 above the contact and (q2 = π) 0.5 below it: c = 0
    x0 = np.array([0.5, 1.0, 0.5, 1.0])
    gg = generalized_gain(fam.hbar(x0, np.array([[0.0, np.pi]])), parse_gain("Gw", True))
    assert gg.singular[0]
    assert np.all(np.isinf(gg.G[0]))
    go = generalized_gain(fam.hbar(x0, np.array([[0.0, np.pi]])), parse_gain("Go", True))
    assert np.all(np.isfinite(go.G))  # Go is defined everywhere (section 5.2)
