"""Pinocchio models of mechanisms balancing on a passive contact, eq. (2.12).

:func:`build_mechanism` turns a :class:`~balance_estimators.gains.tree.KinematicTree` into a
Pinocchio model whose first joint(s) are the passive contact -- a revolute ``RZ`` in 2D, a
``JointModelSpherical`` in 3D -- optionally preceded by the three virtual immobile prismatic
joints ``0 = {x, y, z}`` of the augmented inertia method. :func:`augmented_inertia_hbar`
then computes ``H'`` with ``pin.crba`` at ``q0 = 0`` and the H-bar blocks of eq. (5.1):

``H'Δq̇' = [[H00 H0p H0a], [Hp0 Hpp Hpa], [Ha0 Hap Haa]] [0; Δq̇p; Δq̇a] = [ι0; 0; ιa]`` (2.12)

so that ``ι0 = m Δv_C = H̄0a Δq̇a`` (2.13).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from balance_estimators.errors import GainError
from balance_estimators.gains.hbar import HBar, hbar_block
from balance_estimators.gains.tree import KinematicTree, rotation_about

__all__ = ["Mechanism", "augmented_inertia_hbar", "build_mechanism", "full_crba"]

FloatArray = NDArray[np.float64]

_AXIS_JOINTS = {
    0: (pin.JointModelRX, pin.JointModelPX),
    1: (pin.JointModelRY, pin.JointModelPY),
    2: (pin.JointModelRZ, pin.JointModelPZ),
}


@dataclass(frozen=True, eq=False)
class Mechanism:
    """A Pinocchio model of a tree on a passive contact.

    Attributes:
        model: the Pinocchio model.
        tree: the source tree.
        n_virtual: number of virtual prismatic joints (0 or 3).
        n_passive_v: velocity dimension of the passive contact (1 in 2D, 3 in 3D).
        spherical: True when the passive contact is one spherical joint.
        free_flyer: True when that joint is a free flyer (a floating-base robot model).
    """

    model: pin.Model
    tree: KinematicTree
    n_virtual: int
    n_passive_v: int
    spherical: bool
    free_flyer: bool = False

    @property
    def na(self) -> int:
        """Number of actuated joints."""
        return self.tree.na

    def configuration(self, angles: FloatArray) -> FloatArray:
        """Pinocchio ``q`` for tree joint angles (rad); virtual joints at 0, eq. (2.12)."""
        angles = np.asarray(angles, dtype=np.float64)
        parts: list[FloatArray] = [np.zeros(self.n_virtual)]
        if self.spherical:
            R = np.eye(3)
            for j in range(3):
                R = R @ rotation_about(self.tree.axis[j], angles[j : j + 1])[0]
            quat = pin.Quaternion(R)
            if self.free_flyer:
                parts.append(np.zeros(3))
            parts.append(np.array([quat.x, quat.y, quat.z, quat.w]))
            parts.append(angles[3:])
        else:
            parts.append(angles)
        return np.concatenate(parts)


def _revolute(axis: FloatArray) -> pin.JointModel:
    k = int(np.argmax(np.abs(axis)))
    aligned = np.isclose(axis[k], 1.0) and np.isclose(np.sum(np.abs(axis)), 1.0)
    if aligned:
        return _AXIS_JOINTS[k][0]()
    return pin.JointModelRevoluteUnaligned(np.asarray(axis, dtype=np.float64))


def build_mechanism(
    tree: KinematicTree, virtual: bool = True, free_flyer: bool = False
) -> Mechanism:
    """Pinocchio model of ``tree``; with ``virtual`` the three joints ``0`` of eq. (2.12).

    In 3D the first three (concurrent, massless-connector) revolutes of the tree are merged
    into one spherical joint, the passive contact of section 6.3. With ``free_flyer`` (3D
    only, no virtual joints) that joint is a free flyer instead and a frame ``"contact"``
    marks the contact point: the model a robot description would give.
    """
    if free_flyer and (virtual or tree.n_passive != 3):
        raise GainError("tree: a free-flyer root needs a 3D tree and virtual=False")
    model = pin.Model()
    model.gravity = pin.Motion(
        np.array([0.0, -9.81, 0.0]) if tree.planar else np.array([0.0, 0.0, -9.81]), np.zeros(3)
    )
    parent_id = 0
    n_virtual = 0
    if virtual:
        for k, name in enumerate(("virtual_x", "virtual_y", "virtual_z")):
            parent_id = model.addJoint(parent_id, _AXIS_JOINTS[k][1](), pin.SE3.Identity(), name)
            n_virtual += 1
    spherical = tree.n_passive == 3
    joint_id: dict[int, int] = {}
    start = 0
    if spherical:
        if any(tree.parent[j] != j - 1 for j in range(3)) or np.any(tree.offset[1:3] != 0.0):
            raise GainError("tree: a spherical contact needs three concurrent leading joints")
        if np.any(tree.mass[:2] != 0.0):
            raise GainError("tree: the spherical contact's connector bodies must be massless")
        root = pin.JointModelFreeFlyer() if free_flyer else pin.JointModelSpherical()
        jid = model.addJoint(parent_id, root, pin.SE3(np.eye(3), tree.offset[0]), "contact")
        if free_flyer:
            model.addFrame(pin.Frame("contact", jid, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
        for j in range(3):
            joint_id[j] = jid
        model.appendBodyToJoint(
            jid, pin.Inertia(tree.mass[2], tree.com[2], tree.inertia[2]), pin.SE3.Identity()
        )
        start = 3
    for j in range(start, tree.nv):
        pj = tree.parent[j]
        parent = parent_id if pj < 0 else joint_id[pj]
        if spherical and pj in (0, 1):
            raise GainError("tree: bodies may not hang from the spherical connector joints")
        jid = model.addJoint(
            parent,
            _revolute(tree.axis[j]),
            pin.SE3(np.eye(3), tree.offset[j]),
            tree.joint_names[j],
        )
        joint_id[j] = jid
        model.appendBodyToJoint(
            jid, pin.Inertia(tree.mass[j], tree.com[j], tree.inertia[j]), pin.SE3.Identity()
        )
    return Mechanism(
        model=model,
        tree=tree,
        n_virtual=n_virtual,
        n_passive_v=3 if spherical else tree.n_passive,
        spherical=spherical,
        free_flyer=free_flyer,
    )


def full_crba(model: pin.Model, data: pin.Data, q: FloatArray) -> FloatArray:
    """Symmetric joint-space inertia matrix (``pin.crba`` fills the upper triangle)."""
    M = np.array(pin.crba(model, data, q))
    return np.triu(M) + np.triu(M, 1).T


def augmented_inertia_hbar(mech: Mechanism, angles: FloatArray) -> HBar:
    """H-bar blocks of one pose by the augmented inertia method, eqs. (2.12)–(2.13), (5.1).

    Args:
        mech: a mechanism built with ``virtual=True``.
        angles: (nv,) tree joint angles (rad).
    """
    if mech.n_virtual != 3:
        raise GainError("mechanism: the augmented inertia method needs the virtual joints 0")
    model = mech.model
    data = model.createData()
    q = mech.configuration(angles)
    Hp = full_crba(model, data, q)
    v = [0, 1, 2]
    p = list(range(3, 3 + mech.n_passive_v))
    a = list(range(3 + mech.n_passive_v, model.nv))
    H0a = hbar_block(Hp, v, a, p)
    Haa = hbar_block(Hp, a, a, p)
    com = np.array(pin.centerOfMass(model, data, q))
    mass = float(Hp[0, 0])  # H00 = m·1 for the virtual prismatic joints
    return HBar(H0a=H0a[None], Haa=Haa[None], c=com[None], mass=mass, planar=mech.tree.planar)
