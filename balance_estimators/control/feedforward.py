"""Static feed-forward joint torques: gravity carried by the feet in contact.

Quasi-static equilibrium of the floating-base model with contact wrenches f_c at the soles,

    g(q) = Sᵀ τ + Σ_c J_cᵀ f_c,

splits into the 6 base rows, which fix the contact wrenches (the weight must be carried by
the feet), and the joint rows, which give the torques:

    g_b = Σ_c J_c,bᵀ f_c   →   f = W Aᵀ (A W Aᵀ)⁻¹ g_b,   A = [J_c,bᵀ …],
    τ   = g_j − Σ_c J_c,jᵀ f_c,

with W = diag(w_c I₆) the share of each foot (all of it on the stance foot in single
support). Sent as the servo effort command, τ removes the PD servo's gravity sag so that the
joint reference q_ref of the IK is tracked closely.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

__all__ = ["static_torques"]

FloatArray = NDArray[np.float64]


def static_torques(
    model: pin.Model,
    data: pin.Data,
    q: ArrayLike,
    contact_frames: Sequence[int],
    shares: Sequence[float] | None = None,
    joint_v_indices: ArrayLike | None = None,
) -> FloatArray:
    """Joint torques [N·m] holding configuration q statically on the given contact frames.

    Args:
        model, data: Pinocchio model (free flyer first) and its data.
        q: configuration (nq).
        contact_frames: frame ids of the soles in contact (wrenches act at their origins).
        shares: relative load share per contact (default equal); need not sum to one.
        joint_v_indices: velocity indices of the returned joints (default all after the base).

    Returns:
        τ for the joints (gravity only when no foot is in contact).
    """
    qa = np.asarray(q, dtype=float)
    g = np.asarray(pin.computeGeneralizedGravity(model, data, qa), dtype=float)
    idx = np.arange(6, model.nv) if joint_v_indices is None else np.asarray(joint_v_indices)
    if not contact_frames:
        return g[idx]
    pin.computeJointJacobians(model, data, qa)
    pin.updateFramePlacements(model, data)
    Js = [
        pin.getFrameJacobian(model, data, int(f), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        for f in contact_frames
    ]
    w = np.ones(len(Js)) if shares is None else np.maximum(np.asarray(shares, dtype=float), 1e-3)
    A = np.hstack([J[:, :6].T for J in Js])  # 6 × 6k
    W = np.kron(np.diag(w), np.eye(6))
    f = W @ A.T @ np.linalg.solve(A @ W @ A.T + 1e-9 * np.eye(6), g[:6])
    tau = g.copy()
    for k, J in enumerate(Js):
        tau -= J.T @ f[6 * k : 6 * k + 6]
    return tau[idx]
