"""Figures: mechanism diagrams (Figs. 6.1, 6.3) and gain ellipses along a step (Fig. 6.6).

matplotlib is imported lazily with the Agg backend, so the library never needs a display.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_estimators.gains.evaluate import evaluate
from balance_estimators.gains.families import Family
from balance_estimators.gains.tree import KinematicTree, rotation_about

__all__ = ["forward_points", "gain_ellipse", "plot_gain_ellipses", "plot_mechanisms"]

FloatArray = NDArray[np.float64]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def forward_points(tree: KinematicTree, angles: FloatArray) -> tuple[FloatArray, FloatArray]:
    """World joint origins (nj, 3) and body COMs (nj, 3) of one pose (m)."""
    nj = tree.nv
    rot = np.empty((nj, 3, 3))
    org = np.empty((nj, 3))
    for j in range(nj):
        rj = rotation_about(tree.axis[j], np.array([angles[j]]))[0]
        pj = tree.parent[j]
        rot[j] = rj if pj < 0 else rot[pj] @ rj
        org[j] = tree.offset[j] if pj < 0 else org[pj] + rot[pj] @ tree.offset[j]
    com = org + np.einsum("jik,jk->ji", rot, tree.com)
    return org, com


def _draw_tree(ax: Any, tree: KinematicTree, angles: FloatArray, dims: tuple[int, int]) -> None:
    org, com = forward_points(tree, angles)
    m = tree.mass / max(tree.total_mass, 1e-12)
    a, b = dims
    for j in range(tree.nv):
        ends = [org[k] for k in range(tree.nv) if tree.parent[k] == j and np.any(tree.offset[k])]
        if m[j] > 0 and (not ends or np.linalg.norm(com[j] - org[j]) > 0):
            ends.append(com[j])
        width = 1.0 + 14.0 * m[j]
        for e in ends:
            ax.plot([org[j, a], e[a]], [org[j, b], e[b]], "-", color="0.3", lw=width,
                    solid_capstyle="round")  # fmt: skip
    for j in range(tree.nv):
        ax.plot(org[j, a], org[j, b], "o", color="k", ms=4)
        if m[j] > 0:  # quartered circle at each link COM
            ax.plot(com[j, a], com[j, b], "o", mfc="w", mec="k", ms=7)
            ax.plot(com[j, a], com[j, b], "+", color="k", ms=7)
    ax.set_aspect("equal")


def plot_mechanisms(
    family: Family,
    designs: list[FloatArray],
    labels: list[str],
    path: str | Path,
    pose: FloatArray | None = None,
) -> Path:
    """Diagrams of designs side by side, link thickness ∝ mass (Figs. 6.1, 6.3)."""
    plt = _pyplot()
    if pose is not None:
        q = np.asarray(pose, dtype=np.float64)
    elif callable(getattr(family, "step_poses", None)):  # early swing of the nominal step
        q = family.step_poses(9)[2]  # type: ignore[attr-defined]
    else:  # a gently bent pose shows every link
        q = 0.3 * family.pose_upper
    angles = family.joint_angles(q[None, :])[0]
    dims = (0, 1) if family.planar else (1, 2)
    fig, axes = plt.subplots(1, len(designs), figsize=(2.4 * len(designs), 3.2), squeeze=False)
    for ax, x, label in zip(axes[0], designs, labels, strict=True):
        _draw_tree(ax, family.tree(family.repair(np.asarray(x))), angles, dims)
        ax.axhline(0.0, color="0.6", lw=0.8)
        ax.set_title(label, fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(family.description, fontsize=10)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def gain_ellipse(G: FloatArray, n: int = 64) -> FloatArray:
    """Boundary (n, 2) of {G u : ‖u‖₂ = 1} for a 2×na gain matrix (eq. 5.28)."""
    U, S, _ = np.linalg.svd(G, full_matrices=False)
    t = np.linspace(0.0, 2 * np.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    s = np.zeros(2)
    s[: S.size] = S[:2]
    return np.asarray((U[:, :2] @ (s[:, None] * circle)).T)


def plot_gain_ellipses(
    family: Family,
    x: FloatArray,
    poses: FloatArray,
    path: str | Path,
    gains: tuple[str, ...] = ("Gv:xy", "Gw:xy", "Gm:xy", "Go:xy"),
    title: str = "",
) -> Path:
    """Horizontal gain ellipses at the COM ground projection along a step (Fig. 6.6).

    Each panel shows one gain; each ellipse is ``{G_a u : ‖u‖₂ = 1}`` at one pose, scaled
    to the step's extent and centred on the COM's horizontal position (m).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(gains), figsize=(3.3 * len(gains), 3.6), squeeze=False)
    hb = family.hbar(np.asarray(x), poses)
    com = hb.c[:, :2] if not family.planar else np.stack([hb.c[:, 0], hb.c[:, 1]], axis=1)
    extent = max(float(np.ptp(com[:, 1])), float(np.ptp(com[:, 0])), 0.05)
    for ax, gain in zip(axes[0], gains, strict=True):
        res = evaluate(family, x, poses, gain)
        finite = np.all(np.isfinite(res.gains), axis=(1, 2))
        scale_ref = np.max(res.per_pose[finite]) if np.any(finite) else 1.0
        k = 0.5 * extent / max(scale_ref, 1e-12)
        for i in range(poses.shape[0]):
            if not finite[i] or res.gains.shape[1] < 2:
                continue
            e = gain_ellipse(res.gains[i, :2]) * k + com[i]
            ax.plot(e[:, 0], e[:, 1], "-", lw=1.0, color=plt.cm.viridis(i / max(1, len(poses) - 1)))
        ax.plot(com[:, 0], com[:, 1], "k.-", ms=3, lw=0.6)
        ax.set_title(f"{res.gain}  (max ‖G‖₂ = {scale_ref:.3g})", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal", adjustable="datalim")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out
