"""PNG plots of an analysed bag (matplotlib, Agg backend; no display needed).

* ``<bag>_points.png`` — every balance point's x and y over time with the support polygon's
  extent along that axis shaded (the "foot extents" of thesis Figs. 4.7/4.8), the COM, the
  pushes (red bands), lift-offs (dashed), touchdowns (dotted) and a fall (black).
* ``<bag>_topdown.png`` — top-down view: COM ground track, support polygons at the start,
  at each push and at each touchdown after a push, each estimator's predicted foothold at
  lift-off and the actual landing point, push directions as arrows.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import NDArray

from balance_estimators.bags.convert import ESTIMATOR_COLORS
from balance_estimators.suite import ESTIMATORS

if TYPE_CHECKING:
    from balance_estimators.bags.analyze import BagAnalysis

__all__ = ["MAX_POLYGON_SAMPLES", "plot_analysis", "support_extents"]

MAX_POLYGON_SAMPLES = 1500
"""Support polygons are evaluated on at most this many evenly spaced states per plot."""


def _polygon_at(analysis: BagAnalysis, Q: NDArray[Any], V: NDArray[Any], i: int) -> NDArray[Any]:
    est = analysis.estimator
    rec = analysis.recording
    assert est is not None and rec is not None
    cols = [
        rec.foot_names.index(f.body) if f.body in rec.foot_names else k
        for k, f in enumerate((est.config.left_foot, est.config.right_foot))
    ]
    contacts = (bool(rec.in_contact[i, cols[0]]), bool(rec.in_contact[i, cols[1]]))
    return np.asarray(est.estimate(Q[i], V[i], contacts).support_polygon, dtype=float)


def support_extents(
    analysis: BagAnalysis, samples: int = MAX_POLYGON_SAMPLES
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Sampled state indices and the support polygon's (min x, max x, min y, max y) there
    (NaN without contact)."""
    from balance_estimators.bags.analyze import states_from_recording

    rec = analysis.recording
    est = analysis.estimator
    assert rec is not None and est is not None
    Q, V = states_from_recording(est.robot, rec)
    idx = np.unique(np.linspace(0, len(rec) - 1, min(samples, len(rec))).astype(np.intp))
    ext = np.full((idx.size, 4), np.nan)
    for row, i in enumerate(idx):
        poly = _polygon_at(analysis, Q, V, int(i))
        if poly.size:
            ext[row] = (poly[:, 0].min(), poly[:, 0].max(), poly[:, 1].min(), poly[:, 1].max())
    return idx, ext


def _seconds(analysis: BagAnalysis, stamp_ns: int) -> float:
    return (stamp_ns - analysis.t0_ns) * 1e-9


def _points_figure(analysis: BagAnalysis, path: Path) -> Path:
    rec = analysis.recording
    batch = analysis.estimates
    assert rec is not None and batch is not None
    t = (rec.stamps_ns - analysis.t0_ns) * 1e-9
    idx, ext = support_extents(analysis)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(11, 7), constrained_layout=True)
    for axis, ax in enumerate(axes):
        label = "xy"[axis]
        ax.fill_between(
            t[idx],
            ext[:, 2 * axis],
            ext[:, 2 * axis + 1],
            color="0.85",
            step="mid",
            label="support polygon extent",
        )
        for e, name in enumerate(ESTIMATORS):
            values = np.where(batch.valid[:, e], batch.points[:, e, axis], np.nan)
            ax.plot(t, values, lw=1.1, color=ESTIMATOR_COLORS[name], label=name.upper())
        ax.plot(t, batch.com[:, axis], "k--", lw=0.9, label="COM")
        for p in analysis.pushes:
            ax.axvspan(
                _seconds(analysis, p.push.start_ns),
                _seconds(analysis, p.push.end_ns),
                color="red",
                alpha=0.2,
            )
            if p.liftoff is not None:
                ax.axvline(_seconds(analysis, p.liftoff.stamp_ns), color="0.3", ls="--", lw=0.8)
            if p.touchdown is not None:
                ax.axvline(_seconds(analysis, p.touchdown.stamp_ns), color="0.3", ls=":", lw=0.8)
        if analysis.fall_ns is not None:
            ax.axvline(_seconds(analysis, analysis.fall_ns), color="k", lw=1.5)
        ax.set_ylabel(f"{label} (m)")
        ax.grid(alpha=0.3)
    axes[0].legend(ncol=5, fontsize=8, loc="upper left")
    axes[1].set_xlabel("time (s)" if analysis.t0_ns == 0 else "time since the first state (s)")
    axes[0].set_title(
        f"{analysis.path.name}: balance points (red: push, dashed: lift-off, dotted: touchdown)"
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _closed(poly: NDArray[Any]) -> NDArray[Any]:
    return np.vstack([poly, poly[:1]]) if poly.size else poly


def _topdown_figure(analysis: BagAnalysis, path: Path) -> Path:
    from balance_estimators.bags.analyze import states_from_recording

    rec = analysis.recording
    batch = analysis.estimates
    est = analysis.estimator
    assert rec is not None and batch is not None and est is not None
    Q, V = states_from_recording(est.robot, rec)
    fig, ax = plt.subplots(figsize=(8, 8), constrained_layout=True)
    ax.plot(batch.com[:, 0], batch.com[:, 1], color="0.4", lw=1.0, label="COM ground track")
    first = _polygon_at(analysis, Q, V, 0)
    if first.size:
        ax.plot(*_closed(first)[:, :2].T, color="0.6", lw=1.0, label="support polygon at start")
    labelled: set[str] = set()
    stamps = rec.stamps_ns
    for k, p in enumerate(analysis.pushes):
        i = min(int(np.searchsorted(stamps, p.push.start_ns)), len(rec) - 1)
        poly = _polygon_at(analysis, Q, V, i)
        if poly.size:
            ax.plot(
                *_closed(poly)[:, :2].T,
                color="tab:orange",
                lw=1.0,
                label=None if "push" in labelled else "support polygon at push",
            )
            labelled.add("push")
        j = p.push.impulse[:2]
        norm = float(np.hypot(*j))
        if norm > 0:
            c = batch.com[i, :2]
            ax.annotate(
                f"push {k + 1}",
                xy=(c[0] + 0.1 * j[0] / norm, c[1] + 0.1 * j[1] / norm),
                xytext=(c[0], c[1]),
                arrowprops={"arrowstyle": "->", "color": "red"},
                color="red",
                fontsize=8,
            )
        if p.touchdown is not None:
            poly = _polygon_at(analysis, Q, V, p.touchdown.index)
            if poly.size:
                ax.plot(
                    *_closed(poly)[:, :2].T,
                    color="tab:blue",
                    lw=1.0,
                    label=None if "td" in labelled else "support polygon at touchdown",
                )
                labelled.add("td")
        for e in p.estimators:
            if e.predicted_step is not None:
                ax.plot(
                    *e.predicted_step,
                    "o",
                    color=ESTIMATOR_COLORS[e.name],
                    ms=6,
                    label=None if e.name in labelled else f"{e.name.upper()} at lift-off",
                )
                labelled.add(e.name)
        if p.landing_point is not None:
            ax.plot(
                *p.landing_point,
                "k*",
                ms=12,
                label=None if "landing" in labelled else "actual landing point",
            )
            labelled.add("landing")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{analysis.path.name}: top-down view")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_analysis(analysis: BagAnalysis, out_dir: Path, stem: str | None = None) -> list[Path]:
    """Write both figures of one analysed bag into ``out_dir`` as ``<stem>_points.png`` and
    ``<stem>_topdown.png`` (`stem`: default the bag's name); returns their paths."""
    if analysis.recording is None or len(analysis.recording) == 0:
        return []
    if stem is None:
        stem = analysis.path.name.removesuffix(".mcap")
    return [
        _points_figure(analysis, out_dir / f"{stem}_points.png"),
        _topdown_figure(analysis, out_dir / f"{stem}_topdown.png"),
    ]
