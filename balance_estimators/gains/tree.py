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

from balance_estimators.errors import GainError

__all__ = ["ImpulseTerms", "KinematicTree", "impulse_terms", "rotation_about"]

FloatArray = NDArray[np.float64]

_CHUNK = 2048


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
        spherical_contact: the passive joints form a spherical contact (3D, three
            concurrent revolutes at the origin, a chain whose first two bodies carry no
            mass): :func:`impulse_terms` then uses the contact body's angular velocity ``ω``
            in world axes as the passive velocity coordinates instead of the Euler-angle
            rates. The H-bar blocks (5.1), hence every gain, do not depend on this choice
            of passive coordinates, but the Euler rates are singular at gimbal lock (the
            middle angle at ±π/2) and ill-conditioned near it; ``ω`` never is (as in
            :mod:`~balance_estimators.gains.pinocchio_family`).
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
    spherical_contact: bool = False

    def __post_init__(self) -> None:
        if self.spherical_contact:
            p = self.n_passive
            chain = self.parent[:p] == tuple(range(-1, p - 1))
            if (
                self.planar
                or p != 3
                or not chain
                or np.any(self.offset[:p])
                or np.any(self.mass[: p - 1])
                or np.any(self.inertia[: p - 1])
                or abs(np.linalg.det(self.axis[:p])) < 1e-9
            ):
                raise GainError(
                    "spherical_contact: expected 3 passive revolutes chained at the origin "
                    "with independent axes and massless intermediate bodies"
                )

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
        H: (N, nv, nv) joint-space inertia matrix of the real joints (kg·m²); for a
            ``spherical_contact`` tree its passive rows and columns belong to the contact
            body's angular velocity (world axes) instead of the passive joint rates.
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


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Cross product of (3, n) column stacks."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _mat_vec(R: FloatArray, v: FloatArray) -> FloatArray:
    """``R v`` for R (3, 3, n) and a constant 3-vector v: a sum of scaled columns."""
    out = np.zeros(R.shape[::2])
    for k in range(3):
        if v[k] != 0.0:
            out += R[:, k] * v[k]
    return out


def _rotate(parent: FloatArray, axis: FloatArray, angle: FloatArray) -> FloatArray:
    """``parent @ Rot(axis, angle)`` for (3, 3, n) stacks; column updates for x/y/z axes."""
    k = int(np.argmax(np.abs(axis)))
    if axis[k] == 1.0 and np.count_nonzero(axis) == 1:
        i1, i2 = (k + 1) % 3, (k + 2) % 3
        c, s = np.cos(angle), np.sin(angle)
        out = np.empty_like(parent)
        out[:, k] = parent[:, k]
        out[:, i1] = c * parent[:, i1] + s * parent[:, i2]
        out[:, i2] = c * parent[:, i2] - s * parent[:, i1]
        return out
    Rj = rotation_about(axis, angle).transpose(1, 2, 0)  # (3, 3, n)
    return np.einsum("ikn,kjn->ijn", parent, Rj)


def impulse_terms(tree: KinematicTree, q: FloatArray) -> ImpulseTerms:
    """Blocks ``H``, ``H0`` and ``c`` of ``H'`` (eq. 2.12) for a batch of poses.

    Composite-rigid-body form, vectorised over poses (arrays are laid out pose-last so
    every step is an elementwise numpy operation): with world joint axes ``a_j``, origins
    ``o_j``, motion subspaces ``s_j = [a_j; o_j × a_j]`` (Plücker, at the contact) and
    subtree composites (mass ``M_j``, first moment ``h_j``, rotational inertia ``Ī_j``
    about the contact), the subtree momentum per unit ``q̇_j`` is
    ``f_j = [Ī_j a_j + h_j × (o_j × a_j); M_j (o_j × a_j) + a_j × h_j]``; then
    ``H_ij = s_iᵀ f_j`` for i an ancestor of j (CRBA), and the linear part of ``f_j`` is
    the virtual-joint column ``H0[:, j] = m ∂c/∂q_j``. For a ``spherical_contact`` tree the
    passive columns use ``a_j = e_j`` (world axes, ``o_j = 0``): unit angular velocities of
    the contact body, well defined at every contact orientation.

    Args:
        tree: the mechanism.
        q: (N, nv) joint angles (rad), or (nv,) for one pose.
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
    qt = np.ascontiguousarray(q.T)
    eye = np.repeat(np.eye(3)[:, :, None], n, axis=2)
    rot: list[FloatArray] = []
    org: list[FloatArray] = []
    for j in range(nj):
        pj = tree.parent[j]
        parent_rot = eye if pj < 0 else rot[pj]
        rot.append(_rotate(parent_rot, tree.axis[j], qt[j]))
        base = np.zeros((3, n)) if pj < 0 else org[pj]
        org.append(base + _mat_vec(parent_rot, tree.offset[j]) if np.any(tree.offset[j]) else
                   base.copy())  # fmt: skip
    axis_w = [_mat_vec(rot[j], tree.axis[j]) for j in range(nj)]
    if tree.spherical_contact:  # passive coordinates: ω of the contact body, world axes
        for j in range(tree.n_passive):
            axis_w[j] = np.repeat(np.eye(3)[:, j : j + 1], n, axis=1)
    # per-body first moments h = m p and rotational inertias about the contact
    h = [np.zeros((3, n)) for _ in range(nj)]
    inertia = [np.zeros((3, 3, n)) for _ in range(nj)]
    for j in range(nj):
        m = float(tree.mass[j])
        has_inertia = bool(np.any(tree.inertia[j]))
        if m == 0.0 and not has_inertia:
            continue
        p = org[j] + _mat_vec(rot[j], tree.com[j])
        h[j] = m * p
        Ij = inertia[j]
        if has_inertia:
            d, V = np.linalg.eigh(tree.inertia[j])
            for k in range(3):
                if d[k] > 0.0:
                    col = _mat_vec(rot[j], V[:, k])
                    Ij += d[k] * col[:, None, :] * col[None, :, :]
        if m > 0.0:
            Ij -= m * p[:, None, :] * p[None, :, :]
            diag = m * (p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
            for k in range(3):
                Ij[k, k] += diag
    mass_c = tree.mass.copy()
    for j in range(nj - 1, -1, -1):  # accumulate subtree composites, leaves first
        pj = tree.parent[j]
        if pj >= 0:
            h[pj] = h[pj] + h[j]
            inertia[pj] = inertia[pj] + inertia[j]
            mass_c[pj] += mass_c[j]
    S = np.empty((nj, 6, n))
    F = np.empty((nj, 6, n))
    for j in range(nj):
        a = axis_w[j]
        v0 = _cross(org[j], a)
        S[j, :3], S[j, 3:] = a, v0
        F[j, 3:] = mass_c[j] * v0 + _cross(a, h[j])
        Ia = inertia[j][:, 0] * a[0] + inertia[j][:, 1] * a[1] + inertia[j][:, 2] * a[2]
        F[j, :3] = Ia + _cross(h[j], v0)
    anc = tree.support()  # anc[b, j]: joint j supports body b
    H = np.zeros((nj, nj, n))
    for j in range(nj):
        for i in np.flatnonzero(anc[j]):  # i ancestor of (or equal to) j
            H[i, j] = np.einsum("rn,rn->n", S[i], F[j])
            H[j, i] = H[i, j]
    roots = [j for j in range(nj) if tree.parent[j] < 0]
    mass = float(sum(mass_c[r] for r in roots))
    c = sum(h[r] for r in roots) / mass
    return ImpulseTerms(
        H=np.ascontiguousarray(H.transpose(2, 0, 1)),
        H0=np.ascontiguousarray(F[:, 3:].transpose(2, 1, 0)),
        c=np.ascontiguousarray(np.asarray(c).T),
        mass=mass,
        n_passive=tree.n_passive,
        planar=tree.planar,
    )
