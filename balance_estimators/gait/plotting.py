"""PNG plot of one closed-loop run (`runner.RunResult`): balance points, COM and footsteps.

Two panels (matplotlib, Agg backend; no display needed):

* top-down view: COM ground track, the stepping reference (filtered), the raw SFPE, ICP and 3D
  FPE points, every completed footstep (numbered sole centres) and each push as an arrow at the
  COM position where it started (length ∝ impulse, 1 cm per N·s);
* over time: x and y of the COM and of the balance points [m], pushes as red bands, touchdowns
  as dotted lines, a fall as a black line.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from balance_estimators.gait.runner import RunResult, Scenario

__all__ = ["plot_run", "reference_label"]

_POINT_STYLE = {
    "reference": ("tab:green", "-", 1.6),
    "sfpe": ("tab:red", ":", 0.9),
    "icp": ("tab:blue", ":", 0.9),
    "fpe3d": ("tab:orange", ":", 0.9),
}
_FOOT_COLOR = {"left": "tab:purple", "right": "tab:brown"}


def reference_label(scenario: Scenario) -> str:
    """Legend label of the filtered stepping reference of a run of `scenario`: the reference,
    and the walking one when the run walks on a different point (``walk_reference``)."""
    from balance_estimators.gait.state_machine import GaitParameters

    values = dict(scenario.gait)
    values.setdefault("reference", scenario.reference)
    params = GaitParameters.from_mapping(values)
    label = f"reference (filtered {params.reference.upper()}"
    walks = any(any(c != 0.0 for c in entry[1:]) for entry in scenario.cmd_vel)
    if walks and params.walk_reference not in ("same", params.reference):
        label += f"; walking {params.walk_reference.upper()}"
    return label + ")"


def plot_run(result: RunResult, path: Path, title: str = "") -> Path:
    """Write the figure of `result` to `path` (PNG) and return the path.

    A run without samples (one that failed before its first tick) gets a "no data" figure
    with the title, so a caller always finds the file; the figure is closed also when
    drawing or saving raises.
    """
    fig = plt.figure(figsize=(13, 6.5))
    try:
        if len(result.time) == 0:
            _draw_no_data(fig, title)
        else:
            _draw_run(fig, result, title)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
    finally:
        plt.close(fig)
    return path


def _draw_no_data(fig: Figure, title: str) -> None:
    """The figure of a run without samples: the title and a note."""
    ax = fig.add_subplot()
    ax.set_axis_off()
    ax.text(0.5, 0.5, "no data: the run recorded no samples", ha="center", va="center")
    if title:
        fig.suptitle(title)


def _draw_run(fig: Figure, result: RunResult, title: str) -> None:
    """Draw the two panels of `result` (at least one sample) on `fig`."""
    grid = fig.add_gridspec(2, 2, width_ratios=(1.1, 1.4))
    top = fig.add_subplot(grid[:, 0])
    ax_x = fig.add_subplot(grid[0, 1])
    ax_y = fig.add_subplot(grid[1, 1], sharex=ax_x)
    t = result.time
    reference = reference_label(result.scenario)
    top.plot(result.com[:, 0], result.com[:, 1], "k-", lw=1.4, label="COM")
    for name, (color, style, lw) in _POINT_STYLE.items():
        p = result.points.get(name)
        if p is None or len(p) == 0:
            continue
        label = reference if name == "reference" else name.upper()
        top.plot(p[:, 0], p[:, 1], color=color, ls=style, lw=lw, label=label)
        for ax, k in ((ax_x, 0), (ax_y, 1)):
            ax.plot(t, p[:, k], color=color, ls=style, lw=lw)
    for ax, k in ((ax_x, 0), (ax_y, 1)):
        ax.plot(t, result.com[:, k], "k-", lw=1.4)
    top.plot(*result.left_foot[0, :2], "s", color=_FOOT_COLOR["left"], ms=9, mfc="none")
    top.plot(*result.right_foot[0, :2], "s", color=_FOOT_COLOR["right"], ms=9, mfc="none")
    for i, (ts, foot, centre) in enumerate(result.footsteps, start=1):
        color = _FOOT_COLOR.get(foot, "gray")
        top.plot(centre[0], centre[1], "s", color=color, ms=9)
        top.annotate(str(i), (centre[0], centre[1]), textcoords="offset points", xytext=(5, 5))
        for ax in (ax_x, ax_y):
            ax.axvline(ts, color=color, ls=":", lw=0.8)
    for ts, foot, centre in result.realign_footsteps:
        color = _FOOT_COLOR.get(foot, "gray")
        top.plot(centre[0], centre[1], "D", color=color, ms=7, mfc="white")
        for ax in (ax_x, ax_y):
            ax.axvline(ts, color=color, ls="--", lw=0.6)
    for t0, force, duration in result.pushes:
        for ax in (ax_x, ax_y):
            ax.axvspan(t0, t0 + duration, color="red", alpha=0.2)
        i = int(np.searchsorted(t, t0))
        if i < len(t):
            c = result.com[i]
            d = 0.01 * np.asarray(force[:2]) * duration  # 1 cm per N·s
            top.annotate(
                "", (c[0] + d[0], c[1] + d[1]), (c[0], c[1]),
                arrowprops={"arrowstyle": "->", "color": "red", "lw": 1.5},
            )  # fmt: skip
    if result.fell_at is not None:
        for ax in (ax_x, ax_y):
            ax.axvline(result.fell_at, color="k", lw=1.5)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title("top-down: points, COM, footsteps (■ numbered; ◇ = step back to the stance)")
    top.legend(loc="best", fontsize=8)
    ax_x.set_ylabel("x [m]")
    ax_y.set_ylabel("y [m]")
    ax_y.set_xlabel("time [s]")
    ax_x.set_title("balance points and COM over time (red: pushes, dotted: touchdowns)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
