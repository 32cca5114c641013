"""Constructed feet and transition inputs for the gait tests (biped sole: 0.18 × 0.10 m)."""

from __future__ import annotations

import numpy as np

from balance_estimators.gait.feet import FootState

SOLE_LOCAL = np.array(
    [[0.11, 0.05, -0.05], [-0.07, 0.05, -0.05], [-0.07, -0.05, -0.05], [0.11, -0.05, -0.05]]
)


def make_foot(
    x: float,
    y: float,
    z: float = 0.05,
    *,
    in_contact: bool = True,
    force: float = 150.0,
    yaw: float = 0.0,
    pitch: float = 0.0,
) -> FootState:
    """A foot whose body origin is at (x, y, z); sole 5 cm below it (on the ground at z=0.05)."""
    cy, sy, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    R = Rz @ Ry
    p = np.array([x, y, z])
    corners = p + SOLE_LOCAL @ R.T
    return FootState(
        position=p,
        rotation=R,
        corners=corners,
        in_contact=in_contact,
        normal_force=force if in_contact else 0.0,
        cop=None,
    )


def foot_from_pose(position: np.ndarray, rotation: np.ndarray, ground: float = 0.0) -> FootState:
    """The measured foot that a perfectly tracked pose target gives (contact when sole ≤ 1 mm)."""
    corners = position + SOLE_LOCAL @ rotation.T
    low = float(corners[:, 2].min())
    in_contact = low <= ground + 1e-3
    if in_contact:  # the ground stops the sole
        shift = ground - low
        position = position + np.array([0.0, 0.0, shift])
        corners = corners + np.array([0.0, 0.0, shift])
    return FootState(
        position=np.asarray(position, dtype=float),
        rotation=rotation,
        corners=corners,
        in_contact=in_contact,
        normal_force=150.0 if in_contact else 0.0,
        cop=None,
    )
