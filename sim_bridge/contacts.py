"""Per-foot ground contact wrenches and centres of pressure from MuJoCo's contact forces.

For every active contact i, ``mujoco.mj_contactForce`` gives the force in the contact frame
(rows of ``contact.frame``: normal n_i, tangents t1_i, t2_i). In the world frame

    f_i = f_n,i n_i + f_t1,i t1_i + f_t2,i t2_i                                [N]

is the force geom1 exerts on geom2 (n points from geom1 to geom2). For a foot, with sign
s_i = +1 when the foot owns geom2 and −1 when it owns geom1:

    F = Σ_i s_i f_i,       τ_r = Σ_i s_i (p_i − r) × f_i,                     [N, N·m]
    COP = Σ_i f_n,i p_i / Σ_i f_n,i                                             [m]

with p_i the contact point (``contact.pos``, midway through the penetration) and r the sole
centre (the ``<foot>_sole`` site, else the foot body origin). Everything is in the world frame.
A contact between two geoms of the robot itself (the bundled biped's legs collide with each
other: one foot on or against the other) is internal: it is no foot's ground contact and no
part of the non-foot force.
The combined COP of the support is the normal-force weighted mean of the per-foot COPs.

Timing: after ``mj_step`` the contact arrays belong to the state at the start of that step,
so these are the forces that acted over the last step [t − Δt, t] (the ones that produced the
current velocities).

Cost (it runs every step at 1 kHz): with elliptic cones and condim 3 the contact-frame forces
are a slice of ``efc_force`` (what ``mj_contactForce`` returns), and the formulas above run
per contact in one compiled pass (``_extract_kernel``, numba), applied forces and equality
constraints playing no part. Pyramidal cones or other condims take the numpy path
(``mj_contactForce`` per contact for pyramidal cones, cached contact→foot matrices). The
tests check both paths against ``mj_contactForce``. (The compiled pass replaced an earlier
fast path that shifted ``mj_rnePostConstraint``'s ``cfrc_ext`` per foot: about 3× faster.)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np
from numba import njit
from numpy.typing import NDArray

from balance_estimators.errors import ModelError

__all__ = [
    "ContactExtractor",
    "Contacts",
    "FootContact",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class FootContact:
    """Ground contact of one foot, world frame.

    Attributes:
        name: foot body name.
        in_contact: total normal force ≥ the extractor's threshold.
        force: total contact force on the foot, N.
        torque: total contact torque on the foot about ``reference``, N·m.
        reference: the sole centre the torque is taken about, m.
        cop: centre of pressure, m; equals ``reference`` when there is no normal force.
        normal_force: Σ of the contact-normal force components, N (≥ 0).
        num_points: number of active contact points on the foot.
    """

    name: str
    in_contact: bool
    force: FloatArray
    torque: FloatArray
    reference: FloatArray
    cop: FloatArray
    normal_force: float
    num_points: int


class Contacts(NamedTuple):
    """All foot contacts of one step, as per-foot arrays (row k = foot k).

    An immutable NamedTuple rather than a frozen dataclass because one is built every
    step (a NamedTuple is built ~5× faster); per-foot :class:`FootContact` records are made
    on demand by :attr:`feet`, :meth:`foot` and :meth:`foot_at`.

    Attributes:
        names: foot body names.
        forces: (nf, 3) total contact force per foot, N, world.
        torques: (nf, 3) contact torque per foot about its sole centre, N·m, world.
        references: (nf, 3) sole centres, m, world.
        cops: (nf, 3) centre of pressure per foot, m, world (the sole centre when the foot
            carries no normal force).
        normal_forces: (nf,) Σ contact-normal force per foot, N.
        in_contact: per foot, normal force ≥ threshold.
        num_points: active contact points per foot.
        cop: combined COP of the feet in contact, m (world); the mean of the sole centres
            when no foot is in contact.
        normal_force: Σ normal force over all feet, N.
        other_force: total contact force on robot bodies that are not feet (a fall), N.
    """

    names: tuple[str, ...]
    forces: FloatArray
    torques: FloatArray
    references: FloatArray
    cops: FloatArray
    normal_forces: FloatArray
    in_contact: tuple[bool, ...]
    num_points: tuple[int, ...]
    cop: FloatArray
    normal_force: float
    other_force: FloatArray

    @property
    def any_contact(self) -> bool:
        """Whether any foot is in contact."""
        return any(self.in_contact)

    @property
    def feet(self) -> tuple[FootContact, ...]:
        """Per-foot records, in foot order."""
        return tuple(self.foot_at(k) for k in range(len(self.names)))

    def foot_at(self, k: int) -> FootContact:
        """The record of foot number ``k``."""
        return FootContact(
            self.names[k],
            self.in_contact[k],
            self.forces[k],
            self.torques[k],
            self.references[k],
            self.cops[k],
            float(self.normal_forces[k]),
            self.num_points[k],
        )

    def foot(self, name: str) -> FootContact:
        """The record of foot ``name``; raises KeyError naming the known feet."""
        if name not in self.names:
            raise KeyError(f'foot "{name}" is not tracked; feet: {list(self.names)}')
        return self.foot_at(self.names.index(name))

    @property
    def total_force(self) -> FloatArray:
        """Total contact force on the robot (feet and other bodies), N, world."""
        return self.forces.sum(axis=0) + self.other_force


# a × b = [a]× b with [a]× = Σ_j a_j E_j; _SKEW stacks the three generators E_j as rows (3, 9).
_SKEW = np.array(
    [
        [0, 0, 0, 0, 0, -1, 0, 1, 0],
        [0, 0, 1, 0, 0, 0, -1, 0, 0],
        [0, -1, 0, 1, 0, 0, 0, 0, 0],
    ],
    dtype=np.float64,
)


_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """Row-wise cross product of (n, 3) arrays as two small matmuls (cheaper than np.cross)."""
    return np.matmul((a @ _SKEW).reshape(-1, 3, 3), b[:, :, None])[:, :, 0]


@dataclass(frozen=True)
class _Pattern:
    """Which foot owns which contact, for one list of contact geom pairs (cached)."""

    S: FloatArray  # (nf, ncon) +1 foot owns geom2, −1 foot owns geom1
    A: FloatArray  # (nf, ncon) 1 if the foot owns the contact
    AT: FloatArray  # Aᵀ, contiguous
    counts: tuple[int, ...]
    other: FloatArray | None  # (ncon,) sign of non-foot robot contacts, None if there are none
    dim3: bool  # every contact has condim 3 (max of the two geoms' condim)
    foot_only: bool  # every contact involves a foot


@njit(cache=True, nogil=True)
def _extract_kernel(  # pragma: no cover - compiled; checked against the numpy paths in tests
    efc_force: FloatArray,
    efc_address: NDArray[np.int32],
    dim: NDArray[np.int32],
    geom: NDArray[np.int32],
    pos: FloatArray,
    frame: FloatArray,
    foot_geom: NDArray[np.int64],
    geom_body: NDArray[np.int32],
    robot_geom: NDArray[np.bool_],
    ref: FloatArray,
    threshold: float,
    F: FloatArray,
    tau: FloatArray,
    N: FloatArray,
    cops: FloatArray,
    cop: FloatArray,
    other: FloatArray,
    counts: NDArray[np.int64],
    inc: NDArray[np.bool_],
) -> bool:
    """The per-contact formulas of the module docstring in one compiled pass (elliptic
    cones, condim 3: the contact-frame force is ``efc_force[efc_address:+3]``).

    Fills F, τ (about ``ref``), N, the per-foot and combined COP, the non-foot force, the
    point counts and in-contact flags; returns False (nothing valid) when a contact is not
    condim 3 or has no constraint rows, so the caller falls back to the numpy path.
    """
    ncon = efc_address.shape[0]
    nf = ref.shape[0]
    for i in range(ncon):
        if dim[i] != 3 or efc_address[i] < 0:
            return False
    F[:] = 0.0
    tau[:] = 0.0
    N[:] = 0.0
    cops[:] = 0.0
    other[:] = 0.0
    counts[:] = 0
    for i in range(ncon):
        if robot_geom[geom[i, 0]] and robot_geom[geom[i, 1]]:
            continue  # the robot touching itself (one foot on the other): not ground contact
        a = efc_address[i]
        fn, f1, f2 = efc_force[a], efc_force[a + 1], efc_force[a + 2]
        fw0 = fn * frame[i, 0] + f1 * frame[i, 3] + f2 * frame[i, 6]
        fw1 = fn * frame[i, 1] + f1 * frame[i, 4] + f2 * frame[i, 7]
        fw2 = fn * frame[i, 2] + f1 * frame[i, 5] + f2 * frame[i, 8]
        o1, o2 = foot_geom[geom[i, 0]], foot_geom[geom[i, 1]]
        owned = False
        for k in range(nf):
            s = (1.0 if o2 == k else 0.0) - (1.0 if o1 == k else 0.0)
            if o1 == k or o2 == k:
                owned = True
                counts[k] += 1
                N[k] += fn
                cops[k, 0] += fn * pos[i, 0]
                cops[k, 1] += fn * pos[i, 1]
                cops[k, 2] += fn * pos[i, 2]
            if s != 0.0:
                r0, r1, r2 = pos[i, 0] - ref[k, 0], pos[i, 1] - ref[k, 1], pos[i, 2] - ref[k, 2]
                F[k, 0] += s * fw0
                F[k, 1] += s * fw1
                F[k, 2] += s * fw2
                tau[k, 0] += s * (r1 * fw2 - r2 * fw1)
                tau[k, 1] += s * (r2 * fw0 - r0 * fw2)
                tau[k, 2] += s * (r0 * fw1 - r1 * fw0)
        if not owned:  # a robot body that is not a foot touches the ground
            s = (1.0 if geom_body[geom[i, 1]] > 0 else 0.0) - (
                1.0 if geom_body[geom[i, 0]] > 0 else 0.0
            )
            other[0] += s * fw0
            other[1] += s * fw1
            other[2] += s * fw2
    total = 0.0
    loaded = 0.0
    cop[:] = 0.0
    for k in range(nf):
        total += N[k]
        inc[k] = N[k] >= threshold
        if inc[k]:
            loaded += N[k]
            for j in range(3):
                cop[j] += cops[k, j]
        for j in range(3):
            cops[k, j] = cops[k, j] / N[k] if N[k] > 0.0 else ref[k, j]
    for j in range(3):
        if loaded > 0.0:
            cop[j] /= loaded
        else:
            cop[j] = 0.0
            for k in range(nf):
                cop[j] += ref[k, j]
            cop[j] /= nf
    return True


class ContactExtractor:
    """Computes :class:`Contacts` from a stepped ``MjData``.

    Args:
        model: the MuJoCo model.
        feet: foot body names; a contact belongs to a foot when one of its geoms belongs to
            that body.
        threshold: minimum total normal force for ``in_contact``, N.

    Raises:
        ModelError: a foot body does not exist.
    """

    def __init__(self, model: mujoco.MjModel, feet: Sequence[str], threshold: float = 1.0) -> None:
        self._model = model
        self.feet: tuple[str, ...] = tuple(feet)
        self.threshold = float(threshold)
        bodies = [model.body(i).name for i in range(model.nbody)]
        self._foot_geom = np.full(model.ngeom + 1, -1, dtype=np.int64)  # [-1] for geom -1
        for k, foot in enumerate(self.feet):
            if foot not in bodies:
                raise ModelError(f'foot body "{foot}" is not in the model; bodies: {bodies}')
            self._foot_geom[:-1][model.geom_bodyid == model.body(foot).id] = k
        self._sites: list[int] = []
        self._bodies: list[int] = []
        for foot in self.feet:
            site = foot.replace("_foot", "_sole")
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site) if site != foot else -1
            self._sites.append(int(sid))
            self._bodies.append(int(model.body(foot).id))
        self._nf = len(self.feet)
        self._rows = np.arange(self._nf)[:, None]
        self._site_idx = np.array(self._sites, dtype=np.int64)
        self._all_sites = bool(np.all(self._site_idx >= 0))
        consecutive = self._all_sites and np.array_equal(
            self._site_idx, np.arange(self._sites[0], self._sites[0] + self._nf)
        )
        self._site_slice = slice(self._sites[0], self._sites[0] + self._nf) if consecutive else None
        self._foot_bodies = np.array(self._bodies, dtype=np.int64)
        self._ones = np.ones(self._nf)
        self._k3 = np.arange(3)
        self._buf = np.zeros((64, 6))
        self._pattern: dict[bytes, _Pattern] = {}
        self._geom_body = np.ascontiguousarray(model.geom_bodyid, dtype=np.int32)
        # Geoms of the robot's own kinematic tree (the tree the first foot hangs from): a
        # contact between two of them is internal, never a foot's ground contact.
        root = int(model.body_rootid[model.body(self.feet[0]).id]) if self.feet else -1
        self._robot_geom = np.zeros(model.ngeom + 1, dtype=np.bool_)  # [-1] for geom -1
        self._robot_geom[:-1] = model.body_rootid[model.geom_bodyid] == root
        self._elliptic = int(mujoco.mjtCone.mjCONE_ELLIPTIC)

    def references(self, data: mujoco.MjData) -> FloatArray:
        """Sole centres (nf, 3), m, world, from the last kinematics pass (a copy)."""
        if self._all_sites:
            return data.site_xpos[self._site_idx]
        out = np.empty((self._nf, 3))
        for k in range(self._nf):
            sid = self._sites[k]
            out[k] = data.site_xpos[sid] if sid >= 0 else data.xpos[self._bodies[k]]
        return out

    def _owners(self, geom: NDArray[np.int32], dims: NDArray[np.int32]) -> _Pattern:
        """Sign matrix S (nf, ncon), membership A (nf, ncon) and Aᵀ, counts, non-foot signs."""
        owner1 = self._foot_geom[geom[:, 0]].copy()
        owner2 = self._foot_geom[geom[:, 1]].copy()
        internal = self._robot_geom[geom[:, 0]] & self._robot_geom[geom[:, 1]]
        owner1[internal] = -1  # the robot touching itself: no foot's ground contact
        owner2[internal] = -1
        on2 = owner2[None, :] == self._rows
        on1 = owner1[None, :] == self._rows
        S = on2.astype(np.float64) - on1
        A = (on2 | on1).astype(np.float64)
        nonfoot = A.sum(axis=0) == 0
        other = None
        if nonfoot.any():  # force on the robot: +f on a robot geom2, −f on a robot geom1
            body = self._model.geom_bodyid
            other = (body[geom[:, 1]] > 0).astype(np.float64) - (body[geom[:, 0]] > 0)
            other[~nonfoot] = 0.0  # (an internal contact gives +f − f = 0 here)
        counts = tuple(int(c) for c in A.sum(axis=1))
        dim3 = bool(np.all(dims == 3))  # condim of a geom pair is fixed by the model
        return _Pattern(S, A, np.ascontiguousarray(A.T), counts, other, dim3, other is None)

    def contact_forces(self, data: mujoco.MjData, dim3: bool | None = None) -> FloatArray:
        """Contact-frame forces (ncon, 3) = (normal, tangent 1, tangent 2), N.

        Elliptic cones with condim 3 store exactly this in ``efc_force``; it is read in one
        gather (identical to ``mj_contactForce``, see the tests). Other cones or condims
        call ``mj_contactForce`` per contact. ``dim3``: whether every contact has condim 3
        (computed when None).
        """
        con = data.contact
        if dim3 is None:
            dim3 = bool(con.dim.min() == 3 and con.dim.max() == 3)
        if self._model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC and dim3:
            adr = con.efc_address
            if adr.min() >= 0:
                return data.efc_force[adr[:, None] + self._k3]
        ncon = int(data.ncon)
        if ncon > self._buf.shape[0]:
            self._buf = np.zeros((2 * ncon, 6))
        buf = self._buf
        for i in range(ncon):
            mujoco.mj_contactForce(self._model, data, i, buf[i])
        return buf[:ncon, :3].copy()

    def extract(self, data: mujoco.MjData, feet_pushed: bool = False) -> Contacts:
        """The contacts of the last step (see the module docstring for the formulas).

        Args:
            data: the stepped data.
            feet_pushed: whether ``xfrc_applied`` acts on a foot body this step (unused:
                neither path reads applied forces).

        Elliptic cones with condim 3 (the bundled models): one compiled pass over the
        contacts. Otherwise every contact force is rotated to the world frame and summed in
        numpy. Both paths give the same numbers (see the tests). ``feet_pushed`` is no
        longer needed by either path (kept for callers).
        """
        if self._site_slice is not None:
            ref = data.site_xpos[self._site_slice].copy()
        else:
            ref = self.references(data)
        ncon = int(data.ncon)
        if ncon == 0:
            z = np.zeros((self._nf, 3))
            return self._build(ref, z, z, np.zeros(self._nf), z, (0,) * self._nf, _ZERO3)
        con = data.contact
        if int(self._model.opt.cone) == self._elliptic:
            nf = self._nf
            F, tau, cops = np.empty((nf, 3)), np.empty((nf, 3)), np.empty((nf, 3))
            N, cop, other = np.empty(nf), np.empty(3), np.empty(3)
            counts, inc = np.empty(nf, dtype=np.int64), np.empty(nf, dtype=np.bool_)
            if _extract_kernel(
                data.efc_force,
                con.efc_address,
                con.dim,
                con.geom,
                con.pos,
                con.frame,
                self._foot_geom,
                self._geom_body,
                self._robot_geom,
                ref,
                self.threshold,
                F,
                tau,
                N,
                cops,
                cop,
                other,
                counts,
                inc,
            ):
                return Contacts(
                    self.feet,
                    F,
                    tau,
                    ref,
                    cops,
                    N,
                    tuple(inc.tolist()),
                    tuple(counts.tolist()),
                    cop,
                    float(N.sum()),
                    other,
                )
        key = con.geom.tobytes()
        pat = self._pattern.get(key)
        if pat is None:
            if len(self._pattern) > 4096:
                self._pattern.clear()
            pat = self._pattern[key] = self._owners(con.geom, con.dim)
        pos = con.pos
        fl = self.contact_forces(data, pat.dim3)
        fw = np.matmul(fl[:, None, :], con.frame.reshape(-1, 3, 3))[:, 0, :]  # world, on geom2
        F = pat.S @ fw
        fn = fl[:, 0]
        tau = pat.S @ _cross(pos - pat.AT @ ref, fw)
        other = _ZERO3 if pat.other is None else pat.other @ fw
        copnum = pat.A @ (fn[:, None] * pos)
        return self._build(ref, F, tau, pat.A @ fn, copnum, pat.counts, other)

    def _build(
        self,
        ref: FloatArray,
        F: FloatArray,
        tau: FloatArray,
        N: FloatArray,
        copnum: FloatArray,
        count: tuple[int, ...],
        other: FloatArray = _ZERO3,
    ) -> Contacts:
        Nl = N.tolist()
        thr = self.threshold
        inc = [n >= thr for n in Nl]
        total = sum(Nl)
        if thr > 0.0 and all(inc):  # common case: every foot loaded
            cops = copnum / N[:, None]
            cop = (self._ones @ copnum) / total
        else:
            cops = ref.copy()
            for k, n in enumerate(Nl):
                if n > 0.0:
                    cops[k] = copnum[k] / n
            w = np.array(inc, dtype=np.float64)
            loaded = float(w @ N)
            cop = (w @ copnum) / loaded if loaded > 0.0 else ref.mean(axis=0)
        return Contacts(self.feet, F, tau, ref, cops, N, tuple(inc), count, cop, total, other)
