"""Kinematic trees of rigid links on a passive contact, and their batched impulsive terms.

A :class:`KinematicTree` is the minimal description the gain computations need: revolute
joints (the passive contact group first), one rigid body per joint, every joint frame
aligned with its parent's at zero angle. :func:`impulse_terms` evaluates, for a whole batch
of poses in one vectorised numpy computation, the blocks of the augmented joint-space
inertia matrix ``H'`` of eq. (2.12) that the gains use:

* ``H``  -- the joint-space inertia matrix of the real joints (passive ``p`` and actuated
  ``a``), ``H = sum_b m_b Jv_bᵀ Jv_b + Jω_bᵀ I_b Jω_b``;
* ``H0`` -- the rows of ``H'`` belonging to the three virtual immobile prismatic joints
  ``0 = {x, y, z}`` between contact and world, ``H0 = sum_b m_b Jv_b = m ∂c/∂q`` (kg·m);
* ``c``  -- the vector from the contact point (the tree's origin) to the COM (m).

The Pinocchio model with explicit virtual joints (:mod:`balance_estimators.gains.mechanism`)
computes the same blocks with ``pin.crba``; the tests hold the two to 1e-10.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["ImpulseTerms", "KinematicTree", "impulse_terms", "rotation_about"]

FloatArray = NDArray[np.float64]

_CHUNK = 8192


@dataclass(frozen=True, eq=False)
class KinematicTree:
    """Revolute-joint tree rooted at a passive contact at the world origin.

    Attributes:
        parent: parent joint index of each joint (-1: the contact/world).
        axis: (nj, 3) unit joint axes in the joint's own frame.
        offset: (nj, 3) joint origin in the parent joint's frame (m).
        mass: (nj,) mass of the body carried by each joint (kg); 0 for connector bodies.
        com: (nj, 3) body COM in the joint frame (m).
        inertia: (nj, 3, 3) rotational inertia about the body COM in the joint frame (kg·m²).
        n_passive: number of leading passive joints (1: revolute contact in 2D; 3: the
            spherical contact in 3D, written as three concurrent revolutes x, y, z).
        planar: True for 2D mechanisms, which live in the thesis's x–y plane with gravity
            along −y and joints about z (Fig. 2.7b), so Table 5.1's rows apply verbatim.
        joint_names: a name per joint.
    """

    parent: tuple[int, ...]
    axis: FloatArray
    offset: FloatArray
    mass: FloatArray
    com: FloatArray
    inertia: FloatArray
    n_passive: int
    planar: bool
    joint_names: tuple[str, ...]

    @property
    def nv(self) -> int:
        """Number of joints (= velocity dimension without the virtual joints)."""
        return len(self.parent)

    @property
    def na(self) -> int:
        """Number of actuated joints."""
        return self.nv - self.n_passive

    @property
    def total_mass(self) -> float:
        """Total mass m (kg)."""
        return float(np.sum(self.mass))

    def support(self) -> NDArray[np.bool_]:
        """(nb, nj) matrix: ``[b, j]`` is True when joint j moves body b."""
        n = self.nv
        anc = np.zeros((n, n), dtype=bool)
        for b in range(n):
            j = b
            while j >= 0:
                anc[b, j] = True
                j = self.parent[j]
        return anc


@dataclass(frozen=True, eq=False)
class ImpulseTerms:
    """Batched blocks of the augmented inertia matrix ``H'`` (eq. 2.12) for N poses.

    Attributes:
        H: (N, nv, nv) joint-space inertia matrix of the real joints (kg·m²).
        H0: (N, 3, nv) virtual-prismatic rows ``H0 = m·∂c/∂q`` (kg·m).
        c: (N, 3) contact-to-COM vector (m).
        mass: total mass m (kg).
        n_passive: number of leading passive joints p.
        planar: True for 2D mechanisms (x–y plane, y up).
    """

    H: FloatArray
    H0: FloatArray
    c: FloatArray
    mass: float
    n_passive: int
    planar: bool


def rotation_about(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """Batched Rodrigues rotation matrices, (N, 3, 3), about a fixed unit ``axis`` (rad)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s = np.sin(angle)[:, None, None]
    c = np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def _inertia_sqrt(inertia: FloatArray) -> FloatArray:
    """Per-body L with ``L Lᵀ = I`` (symmetric square root; handles point masses)."""
    w, v = np.linalg.eigh(inertia)
    w = np.clip(w, 0.0, None)
    return np.einsum("bij,bj,bkj->bik", v, np.sqrt(w), v)


def impulse_terms(tree: KinematicTree, q: FloatArray) -> ImpulseTerms:
    """Blocks ``H``, ``H0`` and ``c`` of ``H'`` (eq. 2.12) for a batch of poses.

    Args:
        tree: the mechanism.
        q: (N, nv) joint angles (rad), or (nv,) for one pose.

    Returns:
        The batched :class:`ImpulseTerms`, one vectorised pass per chunk of 8192 poses.
    """
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    if q.shape[0] > _CHUNK:
        parts = [impulse_terms(tree, q[i : i + _CHUNK]) for i in range(0, q.shape[0], _CHUNK)]
        return ImpulseTerms(
            H=np.concatenate([p.H for p in parts]),
            H0=np.concatenate([p.H0 for p in parts]),
            c=np.concatenate([p.c for p in parts]),
            mass=parts[0].mass,
            n_passive=tree.n_passive,
            planar=tree.planar,
        )
    n, nj = q.shape[0], tree.nv
    rot = np.empty((n, nj, 3, 3))
    org = np.empty((n, nj, 3))
    for j in range(nj):
        rj = rotation_about(tree.axis[j], q[:, j])
        pj = tree.parent[j]
        if pj < 0:
            rot[:, j] = rj
            org[:, j] = tree.offset[j]
        else:
            rot[:, j] = rot[:, pj] @ rj
            org[:, j] = org[:, pj] + rot[:, pj] @ tree.offset[j]
    axis_w = np.einsum("njik,jk->nji", rot, tree.axis)

    massive = np.flatnonzero((tree.mass > 0.0) | (np.abs(tree.inertia).sum(axis=(1, 2)) > 0.0))
    anc = tree.support()[massive].astype(np.float64)  # (nb, nj)
    m_b = tree.mass[massive]
    p_b = org[:, massive] + np.einsum("nbik,bk->nbi", rot[:, massive], tree.com[massive])
    diff = p_b[:, :, None, :] - org[:, None, :, :]  # (n, nb, nj, 3)
    jv = np.cross(axis_w[:, None, :, :], diff) * anc[None, :, :, None]  # (n, nb, nj, 3)
    jw = axis_w[:, None, :, :] * anc[None, :, :, None]
    sq = _inertia_sqrt(tree.inertia[massive])  # (nb, 3, 3)
    lw = np.einsum("nbik,bkl->nbil", rot[:, massive], sq)  # world sqrt inertia
    rows_v = np.sqrt(m_b)[None, :, None, None] * jv  # (n, nb, nj, 3)
    rows_w = np.einsum("nbki,nbjk->nbji", lw, jw)  # (n, nb, nj, 3): (Lᵀ Jω) per column
    stack = np.concatenate([rows_v, rows_w], axis=1)  # (n, 2nb, nj, 3)
    stack = stack.transpose(0, 1, 3, 2).reshape(n, -1, nj)
    H = np.matmul(stack.transpose(0, 2, 1), stack)
    H0 = np.einsum("b,nbjk->nkj", m_b, jv)
    mass = float(np.sum(m_b))
    c = np.einsum("b,nbi->ni", m_b, p_b) / mass
    return ImpulseTerms(H=H, H0=H0, c=c, mass=mass, n_passive=tree.n_passive, planar=tree.planar)
