"""Random MuJoCo states for the estimator tests (a plain module: ``conftest`` is shadowed by
test/conftest.py when both are imported by name)."""

from __future__ import annotations

import numpy as np


def random_mujoco_state(
    mj_model: object, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Random qpos (unit root quaternion, joints ±1 rad) and qvel (±1) for a MuJoCo model."""
    nq = mj_model.nq  # type: ignore[attr-defined]
    nv = mj_model.nv  # type: ignore[attr-defined]
    qpos = rng.uniform(-1.0, 1.0, nq)
    qpos[2] += 1.0
    quat = rng.normal(size=4)
    qpos[3:7] = quat / np.linalg.norm(quat)
    qvel = rng.uniform(-1.0, 1.0, nv)
    return qpos, qvel
