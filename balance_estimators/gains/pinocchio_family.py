"""A generic family wrapping any Pinocchio model with a free flyer (e.g. the project robots).

The stance foot's contact point is treated as the passive spherical joint of section 6.3:
an impulse can only push on the contact, never twist it, and the contact point does not
move. With ``J_f = [J_b J_a]`` the contact frame's 6×nv Jacobian (LOCAL_WORLD_ALIGNED,
``[linear; angular]``) and the passive coordinates chosen as the contact frame's angular
velocity ``ω_p``, every admissible velocity is ``q̇ = N [ω_p; q̇a]`` with

``N = [[J_b⁻¹ E, −J_b⁻¹ J_a], [0, 1]]``,  ``E = [0; 1₃]``,

so the contact-rooted joint-space inertia is ``H_r = Nᵀ H N`` and the virtual rows of
eq. (2.12) are ``H0 = m J_com N``. From there the H-bar blocks (5.1) and every gain follow
as for the built-in families. The design parameters are optional per-body mass scale
factors (inertias scale with the mass, every factor > 0); poses are full configurations
``q`` (nq, the free flyer's quaternion in Pinocchio's (x, y, z, w) order). A configuration's
quaternions (and the (cos, sin) pairs of unbounded revolutes) must be unit within 1e-6:
Pinocchio does not normalise them (a non-unit quaternion becomes a matrix that is not a
rotation, and the gains are silently wrong), and neither does this family -- a non-unit
configuration is rejected, as it is usually a caller's bug (e.g. a misordered vector).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import GainError, ModelError
from balance_estimators.gains.families import Family, Limit
from balance_estimators.gains.hbar import HBar, hbar
from balance_estimators.gains.mechanism import Mechanism, full_crba
from balance_estimators.gains.poses import latin_hypercube
from balance_estimators.gains.tree import ImpulseTerms, KinematicTree

__all__ = ["PinocchioFamily"]

FloatArray = NDArray[np.float64]

#: Largest accepted | |q| − 1 | of a configuration's unit quaternions / (cos, sin) pairs.
UNIT_TOLERANCE = 1e-6
_MASS_SCALE = Limit(0.0, reason="a mass scale factor must keep the body's mass positive")


def _unit_blocks(model: pin.Model) -> list[tuple[str, int, int]]:
    """(joint name, first index, size) of every unit-norm block of a configuration q."""
    blocks = []
    for j in range(1, model.njoints):
        joint, kind = model.joints[j], model.joints[j].shortname()
        if kind == "JointModelFreeFlyer":
            blocks.append((model.names[j], joint.idx_q + 3, 4))
        elif kind == "JointModelSpherical":
            blocks.append((model.names[j], joint.idx_q, 4))
        elif kind.startswith("JointModelRUB"):  # unbounded revolute: (cos, sin)
            blocks.append((model.names[j], joint.idx_q, 2))
    return blocks


class PinocchioFamily(Family):
    """Gains of a free-flyer Pinocchio model standing on one foot.

    Args:
        model: a model whose joint 1 is a free flyer.
        contact_frame: name of the stance foot's contact frame (e.g. ``"right_sole"``).
        name: family name used in results.
        mass_bounds: (min, max) of the per-body mass scale factors, 0 < min ≤ max.
    """

    planar = False

    def __init__(
        self,
        model: pin.Model,
        contact_frame: str,
        name: str = "pinocchio",
        mass_bounds: tuple[float, float] = (0.5, 2.0),
        source: str | None = None,
    ) -> None:
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ModelError("model: expected joint 1 to be a free flyer")
        if not model.existFrame(contact_frame):
            feet = [f.name for f in model.frames if "foot" in f.name or "sole" in f.name]
            raise GainError(f'contact_frame "{contact_frame}" is not in the model; try {feet}')
        lo_scale, hi_scale = (float(v) for v in mass_bounds)
        if not (np.isfinite(hi_scale) and 0.0 < lo_scale <= hi_scale):
            raise GainError(
                f"mass_bounds: expected 0 < min ≤ max (finite mass scale factors); got "
                f"({lo_scale:g}, {hi_scale:g})"
            )
        self.model = model
        self.contact_frame = contact_frame
        self.frame_id = model.getFrameId(contact_frame)
        self.source = source
        self.name = name
        self.description = f"Pinocchio model ({source or 'in memory'}) on {contact_frame}"
        bodies = tuple(model.names[j] for j in range(1, model.njoints))
        self.parameter_names = tuple(f"mass_scale:{b}" for b in bodies)
        self.lower = np.full(len(bodies), lo_scale)
        self.upper = np.full(len(bodies), hi_scale)
        self.nominal = np.ones(len(bodies))
        self.limits = (_MASS_SCALE,) * len(bodies)
        self._unit_blocks = _unit_blocks(model)
        self.pose_names = tuple(f"q{i}" for i in range(model.nq))
        lo = np.array(model.lowerPositionLimit, dtype=np.float64)
        hi = np.array(model.upperPositionLimit, dtype=np.float64)
        neutral = np.array(pin.neutral(model))
        lo[:7], hi[:7] = neutral[:7], neutral[:7]
        bad = ~np.isfinite(lo) | ~np.isfinite(hi) | (lo > hi)
        lo[bad], hi[bad] = neutral[bad], neutral[bad]
        self.pose_lower, self.pose_upper = lo, hi
        self.actuated_names = tuple(
            f"{model.names[j]}:{k}" if model.joints[j].nv > 1 else model.names[j]
            for j in range(2, model.njoints)
            for k in range(model.joints[j].nv)
        )

    @classmethod
    def from_mjcf(
        cls, path: str | Path, contact_frame: str, name: str | None = None
    ) -> PinocchioFamily:
        """Load an MJCF robot description (free-flyer root) with ``pin.buildModelFromMJCF``.

        Raises:
            ModelError: naming ``model`` when the file is missing or does not parse.
        """
        p = Path(path)
        if not p.is_file():
            raise ModelError(f'model: "{p}" does not exist')
        try:
            model = pin.buildModelFromMJCF(str(p))
        except (RuntimeError, ValueError) as exc:  # the parser's text, e.g. "(1): expected <"
            raise ModelError(f'model: Pinocchio could not load "{p}" as MJCF: {exc}') from None
        return cls(model, contact_frame, name or p.stem, source=str(p))

    def __reduce__(self) -> tuple[object, ...]:
        if self.source is not None:
            return (PinocchioFamily.from_mjcf, (self.source, self.contact_frame, self.name))
        return (PinocchioFamily, (self.model, self.contact_frame, self.name))

    def default_poses(self) -> FloatArray:
        """The neutral configuration (standing as described)."""
        return np.array(pin.neutral(self.model))[None, :]

    def key_poses(self, method: str = "lhs", n: int = 64, seed: int = 0) -> FloatArray:
        """Latin-hypercube poses within the joint limits, base at the neutral pose; every
        quaternion and (cos, sin) pair (sampled component by component) normalised to unit
        norm, as :meth:`check_poses` requires."""
        if method != "lhs":
            raise GainError('poses: the pinocchio family generates key poses with "lhs" only')
        P = latin_hypercube(self.pose_lower, self.pose_upper, n, seed)
        neutral = np.array(pin.neutral(self.model))
        for _, start, size in self._unit_blocks:
            block = P[:, start : start + size]
            norms = np.linalg.norm(block, axis=1, keepdims=True)
            unit = np.where(
                norms > 1e-9,
                block / np.where(norms > 1e-9, norms, 1.0),
                neutral[start : start + size],
            )
            P[:, start : start + size] = unit
        return P

    def check_poses(self, poses: ArrayLike | None) -> FloatArray:
        """Validate configurations (None: :meth:`default_poses`): (N, nq), finite, and every
        quaternion (x, y, z, w) and unbounded-revolute (cos, sin) pair of unit norm within
        :data:`UNIT_TOLERANCE`.

        Raises:
            GainError: naming ``poses``, the pose and the joint on a non-unit quaternion.
        """
        P = super().check_poses(poses)
        for name, start, size in self._unit_blocks:
            norms = np.linalg.norm(P[:, start : start + size], axis=1)
            bad = np.flatnonzero(np.abs(norms - 1.0) > UNIT_TOLERANCE)
            if bad.size:
                i = int(bad[0])
                what = "quaternion (x, y, z, w)" if size == 4 else "(cos, sin) pair"
                raise GainError(
                    f'poses: pose {i} has a {what} of norm {norms[i]:.9g} for joint "{name}" '
                    f"(q[{start}:{start + size}]); expected a unit norm (within "
                    f"{UNIT_TOLERANCE:g}) -- normalise it ({bad.size} such poses)"
                )
        return P

    def tree(self, x: FloatArray) -> KinematicTree:
        raise GainError("family: a Pinocchio family has no kinematic tree; use hbar()")

    def mechanism(self, x: FloatArray, virtual: bool = True) -> Mechanism:
        raise GainError("family: a Pinocchio family has no contact-rooted mechanism")

    def joint_angles(self, poses: FloatArray) -> FloatArray:
        return np.asarray(poses, dtype=np.float64)

    def scaled_model(self, x: FloatArray) -> pin.Model:
        """A copy of the model with body j's inertia scaled by ``x[j]``."""
        model = self.model.copy()
        for j in range(1, model.njoints):
            s = float(x[j - 1])
            if s != 1.0:
                inertia = model.inertias[j]
                model.inertias[j] = pin.Inertia(
                    inertia.mass * s, inertia.lever.copy(), inertia.inertia * s
                )
        return model

    def impulse_terms(self, x: FloatArray, poses: FloatArray) -> ImpulseTerms:
        """Contact-rooted ``H``, ``H0`` and ``c`` for every pose (Pinocchio per pose)."""
        model = self.scaled_model(x)
        data = model.createData()
        n = poses.shape[0]
        nv, na = model.nv, model.nv - 6
        Hs = np.empty((n, 3 + na, 3 + na))
        H0s = np.empty((n, 3, 3 + na))
        cs = np.empty((n, 3))
        E = np.vstack([np.zeros((3, 3)), np.eye(3)])
        Nmat = np.zeros((nv, 3 + na))
        Nmat[6:, 3:] = np.eye(na)
        mass = float(pin.computeTotalMass(model))
        for i in range(n):
            q = poses[i]
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            H = full_crba(model, data, q)
            J = pin.getFrameJacobian(model, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
            Jb_inv = np.linalg.inv(J[:, :6])
            Nmat[:6, :3] = Jb_inv @ E
            Nmat[:6, 3:] = -Jb_inv @ J[:, 6:]
            Jcom = pin.jacobianCenterOfMass(model, data, q)
            Hs[i] = Nmat.T @ H @ Nmat
            H0s[i] = mass * Jcom @ Nmat
            cs[i] = data.com[0] - data.oMf[self.frame_id].translation
        return ImpulseTerms(H=Hs, H0=H0s, c=cs, mass=mass, n_passive=3, planar=False)

    def hbar(self, x: FloatArray, poses: FloatArray) -> HBar:
        return hbar(self.impulse_terms(x, poses))
