"""Centroidal quantities against MuJoCo's own subtree computation (centroidal.py)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from estimator_states import random_mujoco_state

from balance_estimators.centroidal import (
    centroidal_momentum_state,
    centroidal_state,
    point_mass_state,
)
from balance_estimators.robot import load_robot, mujoco_to_pinocchio


def _compare_with_mujoco(path: Path, n: int, seed: int) -> float:
    robot = load_robot(path)
    data = robot.create_data()
    mj = mujoco.MjModel.from_xml_path(str(path))
    md = mujoco.MjData(mj)
    rng = np.random.default_rng(seed)
    root = mj.body(robot.root_body).id
    worst = 0.0
    for _ in range(n):
        md.qpos[:], md.qvel[:] = random_mujoco_state(mj, rng)
        mujoco.mj_forward(mj, md)
        mujoco.mj_subtreeVel(mj, md)
        s = mujoco_to_pinocchio(robot, md.qpos, md.qvel)
        c = centroidal_state(robot.model, data, s.q, s.v)
        worst = max(
            worst,
            float(np.abs(c.com - md.subtree_com[root]).max()),
            float(np.abs(c.com_velocity - md.subtree_linvel[root]).max()),
            float(np.abs(c.angular_momentum - md.subtree_angmom[root]).max()),
        )
        np.testing.assert_allclose(c.inertia @ c.average_angular_velocity, c.angular_momentum)
        # the gait's per-tick measurement (pin.computeCentroidalMomentum): the same, k per mass
        com, com_v, spin = centroidal_momentum_state(robot.model, data, s.q, s.v)
        worst = max(
            worst,
            float(np.abs(com - md.subtree_com[root]).max()),
            float(np.abs(com_v - md.subtree_linvel[root]).max()),
            float(np.abs(spin * c.mass - md.subtree_angmom[root]).max()),
        )
    return worst


def test_small_model_matches_mujoco(small_mjcf: Path) -> None:
    """COM, COM velocity and k_C (both centroidal_state and centroidal_momentum_state) equal
    MuJoCo's subtree_com/linvel/angmom to 1e-9 (small model)."""
    assert _compare_with_mujoco(small_mjcf, 20, 0) < 1e-9


@pytest.mark.parametrize("name", ["biped", "humanoid"])
def test_bundled_models_match_mujoco(name: str, request: pytest.FixtureRequest) -> None:
    """COM, COM velocity and k_C equal MuJoCo's subtree values to 1e-9 on random states."""
    path = request.getfixturevalue(f"{name}_path")
    assert _compare_with_mujoco(path, 20, 1) < 1e-9


def test_angular_momentum_transfer_to_cog() -> None:
    """k_G = k_C + (C − G) × m v_C: a point mass at height h moving at v has |k_G| = m h v."""
    s = point_mass_state(2.0, [0.0, 0.0, 0.8], [0.5, 0.0, 0.0])
    np.testing.assert_allclose(s.angular_momentum_about([0.0, 0.0, 0.0]), [0.0, 2 * 0.8 * 0.5, 0])
