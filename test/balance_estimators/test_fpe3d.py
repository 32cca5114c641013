"""3D FPE (section 3.1): plane from k_G, relation to the GFPE plane and to the ICP."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_estimators.centroidal import point_mass_state
from balance_estimators.fpe3d import fpe3d, fpe3d_plane_normal
from balance_estimators.gfpe import gfpe
from balance_estimators.ground import FlatGround
from balance_estimators.icp import icp
from balance_estimators.status import Status
from balance_estimators.support_polygon import support_polygon

INERTIA = np.diag([2.5, 2.0, 0.8])
FOOT = support_polygon([[[-0.1, -0.05, 0], [0.1, -0.05, 0], [0.1, 0.05, 0], [-0.1, 0.05, 0]]])


def test_plane_equals_gfpe_plane_without_centroidal_momentum() -> None:
    """k_C = 0 (pure translation): the 3D FPE plane normal is ± the GFPE plane normal (3.1)."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        v = rng.uniform(-1, 1, 3)
        s = point_mass_state(30.0, [*rng.uniform(-0.05, 0.05, 2), 0.7], v, INERTIA)
        n3 = fpe3d(s, FlatGround()).plane_normal
        ng = gfpe(s, [0, 0, 0], FOOT, FlatGround()).plane_normal
        assert abs(float(n3 @ ng)) == pytest.approx(1.0, abs=1e-12)


def test_plane_normal_follows_horizontal_k_g() -> None:
    """n̂ ∥ horizontal part of k_G = k_C + (C − G) × m v_C (section 3.1)."""
    k_c = np.array([0.3, -0.2, 0.5])
    s = point_mass_state(30.0, [0, 0, 0.7], [0.2, 0.1, 0], INERTIA, k_c)
    kg = k_c + np.cross([0, 0, 0.7], 30.0 * np.array([0.2, 0.1, 0]))
    n = fpe3d_plane_normal(s, np.zeros(3))
    assert n is not None
    np.testing.assert_allclose(n, [kg[0], kg[1], 0] / np.hypot(kg[0], kg[1]))


def test_point_lies_ahead_of_the_motion() -> None:
    """For a translating body F − G points along the horizontal COM velocity."""
    s = point_mass_state(30.0, [0, 0, 0.7], [0.3, 0.4, 0], INERTIA)
    r = fpe3d(s, FlatGround())
    d = r.point[:2]
    assert d @ np.array([0.3, 0.4]) > 0 and abs(d[0] * 0.4 - d[1] * 0.3) < 1e-12


def test_icp_and_3d_fpe_coincide_in_the_small_velocity_limit() -> None:
    """Point mass, no angular momentum: |F − G| / |ξ − G| → 1 as v → 0 (the ICP is the
    small-φ limit of eq. 2.10, sections 2.2 and 4.2). Ratios at 1, 0.1, 0.01 m/s."""
    ratios = []
    for v in (1.0, 0.1, 0.01):
        s = point_mass_state(30.0, [0, 0, 0.7], [v, 0, 0])
        f = fpe3d(s, FlatGround()).point[0]
        x = icp(s, FlatGround()).point[0]
        ratios.append(f / x)
    errs = [abs(r - 1.0) for r in ratios]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-4
    assert all(r < 1.0 for r in ratios)  # impact losses: the FPE steps short of the ICP


def test_no_horizontal_momentum_is_degenerate() -> None:
    """k_G,h = 0 (pure vertical motion) → DEGENERATE at G; at rest → ZERO_VELOCITY."""
    r = fpe3d(point_mass_state(30.0, [0, 0, 0.7], [0, 0, 0.3]), FlatGround())
    assert r.status == Status.DEGENERATE and np.isfinite(r.point).all()
    r = fpe3d(point_mass_state(30.0, [0, 0, 0.7], [0, 0, 0]), FlatGround())
    assert r.status == Status.ZERO_VELOCITY and r.valid


def test_spin_changes_the_plane() -> None:
    """Angular momentum about the vertical does not tilt the plane; about a horizontal axis it
    rotates it (the 3D FPE includes k_C, unlike the GFPE)."""
    base = point_mass_state(30.0, [0, 0, 0.7], [0.3, 0, 0], INERTIA)
    spun = point_mass_state(30.0, [0, 0, 0.7], [0.3, 0, 0], INERTIA, [2.0, 0, 0])
    n0, n1 = fpe3d(base, FlatGround()).plane_normal, fpe3d(spun, FlatGround()).plane_normal
    assert math.degrees(math.acos(abs(float(n0 @ n1)))) > 5.0
