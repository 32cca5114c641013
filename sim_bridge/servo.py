"""PD joint servos with torque limits, run inside MuJoCo's actuator model.

Each joint of a bundled model has one MuJoCo ``<position>`` actuator (affine bias). The servo
law of joint i is

    τ_i = clamp(k_p,i (q*_i − q_i) + k_d,i (q̇*_i − q̇_i) + τ_ff,i,  ±τ_max,i)      [N·m]

with position target q* (rad), velocity target q̇* (rad/s), feed-forward effort τ_ff (N·m)
and the actuator's ``forcerange`` τ_max. It is written into MuJoCo's actuator parameters

    gain = k_p,  bias = (k_d q̇* + τ_ff,  −k_p,  −k_d),  ctrl = q*,

so MuJoCo evaluates it in C at every step (no per-step Python work) and the ``implicitfast``
integrator treats the −k_d q̇ term implicitly (stable at 1 kHz with stiff gains). A new
command only rewrites ``ctrl`` and the constant bias term.

Command bounds (:meth:`ServoBank.set_command`):

* a target of absurd magnitude is refused (StateError, previous command held): |q*| >
  :data:`MAX_POSITION_TARGET` rad, |q̇*| > :data:`MAX_VELOCITY_TARGET` rad/s, |τ_ff| >
  :data:`MAX_EFFORT` N·m. (MuJoCo treats |ctrl| > 1e10 as "bad" and then ignores every
  actuator's control, silently, so such a target must never reach ``ctrl``.)
* a position target of a limited joint is clipped to its ``range`` (the joint cannot get
  there; a target far outside only winds the PD up against the joint limit);
* with ``clip_efforts`` the feed-forward is clipped to the actuator's ``forcerange`` (the
  ROS node does this; the in-process default leaves it, since the servo output is clamped to
  ``forcerange`` anyway and the thesis experiments send feed-forwards above it).

What was clipped is returned (one line per joint), so a caller can report it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import ConfigError, StateError

__all__ = [
    "MAX_EFFORT",
    "MAX_POSITION_TARGET",
    "MAX_VELOCITY_TARGET",
    "JointCommand",
    "ServoBank",
    "ServoGains",
    "gains_for_joints",
]

FloatArray = NDArray[np.float64]

MAX_POSITION_TARGET = 1e4
"""Largest accepted |position target|, rad (≈ 1600 turns: room for a continuous joint)."""
MAX_VELOCITY_TARGET = 1e3
"""Largest accepted |velocity target|, rad/s (≈ 9500 rpm)."""
MAX_EFFORT = 1e6
"""Largest accepted |feed-forward effort|, N·m (before clipping to the force range)."""


@dataclass(frozen=True)
class ServoGains:
    """PD gains of one joint group.

    Attributes:
        kp: position gain, N·m/rad (≥ 0).
        kd: velocity gain, N·m·s/rad (≥ 0).
    """

    kp: float
    kd: float


@dataclass(frozen=True)
class JointCommand:
    """The command currently held by the servos, in model joint order.

    Attributes:
        positions: position targets q*, rad.
        velocities: velocity targets q̇*, rad/s.
        efforts: feed-forward efforts τ_ff, N·m.
    """

    positions: FloatArray
    velocities: FloatArray
    efforts: FloatArray


def gains_for_joints(
    joint_names: Sequence[str], groups: Mapping[str, ServoGains]
) -> tuple[FloatArray, FloatArray]:
    """Per-joint (k_p, k_d) arrays from per-group gains.

    A joint takes the gains of the longest group name contained in its name, so a group
    ``ankle_yaw`` overrides ``ankle`` for ``left_ankle_yaw``.

    Raises:
        ConfigError: a joint matches no group, or a gain is negative or not finite.
    """
    for name, g in groups.items():
        if not (math.isfinite(g.kp) and math.isfinite(g.kd) and g.kp >= 0.0 and g.kd >= 0.0):
            raise ConfigError(
                f'servo group "{name}": kp and kd must be finite and >= 0; got {g.kp}, {g.kd}'
            )
    kp = np.zeros(len(joint_names))
    kd = np.zeros(len(joint_names))
    for i, joint in enumerate(joint_names):
        matches = [g for g in groups if g in joint]
        if not matches:
            raise ConfigError(
                f'joint "{joint}" matches no servo gain group; groups: {sorted(groups)} '
                "(a group applies to every joint whose name contains it)"
            )
        best = max(matches, key=len)
        kp[i], kd[i] = groups[best].kp, groups[best].kd
    return kp, kd


def _as_vector(
    values: ArrayLike, n: int, what: str, per: str, limit: float, unit: str
) -> FloatArray:
    try:
        a = np.asarray(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise StateError(f"{what} must be {n} numbers (one per {per}); got {values!r}") from None
    if a.shape[0] != n:
        raise StateError(f"{what} must have length {n} (one per {per}); got {a.shape[0]}")
    if not np.all(np.isfinite(a)):
        bad = [i for i in range(n) if not math.isfinite(float(a[i]))]
        raise StateError(f"{what} must be finite; entries {bad} are NaN or inf")
    if np.any(np.abs(a) > limit):
        bad = [i for i in range(n) if abs(float(a[i])) > limit]
        raise StateError(
            f"{what} must be within ±{limit:g} {unit}; entries {bad} are "
            f"{[float(a[i]) for i in bad]}"
        )
    return a


class ServoBank:
    """The PD servos of all actuated joints of one MuJoCo model.

    Args:
        model: the MuJoCo model; it must have exactly one joint-transmission actuator per
            hinge/slide joint (the bundled models do). Its actuator gain/bias parameters
            are overwritten.
        joint_names: actuated joints in model order.
        kp, kd: per-joint gains (N·m/rad, N·m·s/rad), model order.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        joint_names: Sequence[str],
        kp: FloatArray,
        kd: FloatArray,
    ) -> None:
        self._model = model
        self.joint_names: tuple[str, ...] = tuple(joint_names)
        self._index = {n: i for i, n in enumerate(self.joint_names)}
        n = len(self.joint_names)
        act_of_joint = np.full(n, -1, dtype=np.int64)
        for a in range(model.nu):
            if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
                continue
            jname = model.joint(int(model.actuator_trnid[a, 0])).name
            if jname in self._index:
                act_of_joint[self._index[jname]] = a
        missing = [self.joint_names[i] for i in range(n) if act_of_joint[i] < 0]
        if missing:
            raise ConfigError(f"joints without a joint actuator: {missing}")
        self._act = act_of_joint
        self._contiguous = bool(np.array_equal(act_of_joint, np.arange(n)) and model.nu == n)
        self.kp = np.array(kp, dtype=np.float64)
        self.kd = np.array(kd, dtype=np.float64)
        model.actuator_gaintype[act_of_joint] = mujoco.mjtGain.mjGAIN_FIXED
        model.actuator_biastype[act_of_joint] = mujoco.mjtBias.mjBIAS_AFFINE
        model.actuator_gainprm[act_of_joint, :] = 0.0
        model.actuator_gainprm[act_of_joint, 0] = self.kp
        model.actuator_biasprm[act_of_joint, :] = 0.0
        model.actuator_biasprm[act_of_joint, 1] = -self.kp
        model.actuator_biasprm[act_of_joint, 2] = -self.kd
        model.actuator_ctrllimited[act_of_joint] = 0
        self.torque_limits = np.array(
            [model.actuator_forcerange[a, 1] for a in act_of_joint], dtype=np.float64
        )
        joint_of = model.actuator_trnid[act_of_joint, 0]
        limited = model.jnt_limited[joint_of].astype(bool)
        self.position_lower = np.where(limited, model.jnt_range[joint_of, 0], -np.inf)
        """Position target floor per joint, rad: the joint range's, −inf if unlimited."""
        self.position_upper = np.where(limited, model.jnt_range[joint_of, 1], np.inf)
        """Position target ceiling per joint, rad: the joint range's, +inf if unlimited."""
        flimited = model.actuator_forcelimited[act_of_joint].astype(bool)
        self.effort_lower = np.where(flimited, model.actuator_forcerange[act_of_joint, 0], -np.inf)
        """Feed-forward floor per joint (``clip_efforts``), N·m; −inf if not force-limited."""
        self.effort_upper = np.where(flimited, model.actuator_forcerange[act_of_joint, 1], np.inf)
        """Feed-forward ceiling per joint (``clip_efforts``), N·m; +inf if not force-limited."""
        self._q = np.zeros(n)
        self._v = np.zeros(n)
        self._tau = np.zeros(n)

    @property
    def command(self) -> JointCommand:
        """A copy of the command currently held (model order)."""
        return JointCommand(self._q.copy(), self._v.copy(), self._tau.copy())

    def indices(self, names: Sequence[str]) -> NDArray[np.int64]:
        """Model-order indices of ``names``.

        Raises:
            StateError: an unknown or repeated name (the message lists the known joints).
        """
        idx = np.empty(len(names), dtype=np.int64)
        for k, name in enumerate(names):
            i = self._index.get(name)
            if i is None:
                raise StateError(
                    f'joint "{name}" is not in the model; known joints: {list(self.joint_names)}'
                )
            idx[k] = i
        if len(set(idx.tolist())) != len(idx):
            raise StateError(f"joint names must not repeat; got {list(names)}")
        return idx

    def set_command(
        self,
        data: mujoco.MjData,
        names: Sequence[str] | None,
        positions: ArrayLike,
        velocities: ArrayLike | None = None,
        efforts: ArrayLike | None = None,
        clip_efforts: bool = False,
    ) -> tuple[str, ...]:
        """Validate a command for ``names`` (None = all joints, model order) and apply it.

        Empty or None ``velocities``/``efforts`` mean zero. Joints not named keep their
        previous command. Nothing changes unless every check passes. Position targets of
        limited joints are clipped to the joint range, and with ``clip_efforts`` the
        feed-forward efforts to the actuator force range (see the module docstring).

        Returns:
            One line per clipped value (joint, what, requested → applied), empty if none.

        Raises:
            StateError: unknown/repeated names, lengths differing from ``names``, NaN/inf,
                a magnitude above MAX_POSITION_TARGET / MAX_VELOCITY_TARGET / MAX_EFFORT.
        """
        idx = np.arange(len(self.joint_names)) if names is None else self.indices(list(names))
        n = len(idx)
        per = "model joint" if names is None else "joint name"
        q = _as_vector(positions, n, "position targets", per, MAX_POSITION_TARGET, "rad")
        v = (
            np.zeros(n)
            if velocities is None or np.size(velocities) == 0
            else _as_vector(velocities, n, "velocity targets", per, MAX_VELOCITY_TARGET, "rad/s")
        )
        tau = (
            np.zeros(n)
            if efforts is None or np.size(efforts) == 0
            else _as_vector(efforts, n, "feed-forward efforts", per, MAX_EFFORT, "N·m")
        )
        clipped: list[str] = []
        q_c = np.clip(q, self.position_lower[idx], self.position_upper[idx])
        if not np.array_equal(q_c, q):
            clipped += self._describe(idx, q, q_c, "position target", "rad")
        if clip_efforts:
            tau_c = np.clip(tau, self.effort_lower[idx], self.effort_upper[idx])
            if not np.array_equal(tau_c, tau):
                clipped += self._describe(idx, tau, tau_c, "feed-forward effort", "N·m")
            tau = tau_c
        self._q[idx] = q_c
        self._v[idx] = v
        self._tau[idx] = tau
        self.write(data)
        return tuple(clipped)

    def _describe(
        self, idx: NDArray[np.int64], asked: FloatArray, got: FloatArray, what: str, unit: str
    ) -> list[str]:
        return [
            f"{self.joint_names[int(i)]} {what} {float(a):.6g} {unit} clipped to {float(g):.6g}"
            for i, a, g in zip(idx, asked, got, strict=True)
            if a != g
        ]

    def write(self, data: mujoco.MjData) -> None:
        """Write the held command into MuJoCo's ``ctrl`` and the actuators' bias term."""
        b0 = self.kd * self._v + self._tau
        if self._contiguous:
            data.ctrl[:] = self._q
            self._model.actuator_biasprm[:, 0] = b0
        else:
            data.ctrl[self._act] = self._q
            self._model.actuator_biasprm[self._act, 0] = b0
