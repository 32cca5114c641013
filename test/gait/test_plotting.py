"""gait.plotting: the run plot's legend names the reference the run stepped on, and
`plot_run` draws degenerate runs (empty, one sample, all NaN) without leaking figures."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest

from balance_estimators.gait import runner
from balance_estimators.gait.plotting import plot_run, reference_label


def test_the_reference_label_names_the_stepping_reference() -> None:
    assert reference_label(runner.scenario(reference="fpe3d")) == "reference (filtered FPE3D)"
    assert reference_label(runner.scenario()) == "reference (filtered SFPE)"


def test_a_walking_run_names_the_walking_reference_when_it_differs() -> None:
    walk = ((0.5, 0.1, 0.0),)
    assert (
        reference_label(runner.scenario(cmd_vel=walk))
        == "reference (filtered SFPE; walking ICP)"  # the default walker
    )
    same = runner.scenario(cmd_vel=walk, gait={"walk_reference": "same"})
    assert reference_label(same) == "reference (filtered SFPE)"
    sfpe = runner.scenario(cmd_vel=walk, reference="icp", gait={"walk_reference": "sfpe"})
    assert reference_label(sfpe) == "reference (filtered ICP; walking SFPE)"
    stop_only = runner.scenario(cmd_vel=((0.5, 0.0, 0.0),))
    assert reference_label(stop_only) == "reference (filtered SFPE)"


# ---------------------------------------------------------------- plot_run on degenerate runs
# (review item 6: an empty run raised IndexError and left its figure open)


@pytest.fixture(scope="module")
def short_run() -> runner.RunResult:
    """A real 50 ms standing run (10 control ticks)."""
    return runner.run(runner.scenario(duration=0.05))


def _first(result: runner.RunResult, k: int) -> runner.RunResult:
    """`result` cut to its first `k` samples (every per-tick series)."""
    n = len(result.time)
    cut: dict[str, Any] = {}
    for f in dataclasses.fields(result):
        v = getattr(result, f.name)
        if isinstance(v, np.ndarray) and v.ndim >= 1 and v.shape[0] == n:
            cut[f.name] = v[:k]
        elif f.name == "points":
            cut[f.name] = {name: p[:k] for name, p in v.items()}
        elif f.name in ("states", "stance"):
            cut[f.name] = v[:k]
    return dataclasses.replace(result, **cut)


def _is_png(path: Path) -> bool:
    return path.is_file() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_empty_run_gets_a_no_data_figure_and_no_figure_stays_open(
    short_run: runner.RunResult, tmp_path: Path
) -> None:
    """No samples (a run that failed before its first tick): a "no data" PNG, not an
    IndexError on the first foot position; the figure is closed."""
    plt.close("all")
    empty = _first(short_run, 0)
    assert len(empty.time) == 0 and empty.left_foot.shape == (0, 3)
    out = plot_run(empty, tmp_path / "empty.png", "a title")
    assert out == tmp_path / "empty.png" and _is_png(out)
    assert plt.get_fignums() == []


@pytest.mark.parametrize("samples", [1, 10])
def test_one_sample_and_a_short_run_are_plotted(
    short_run: runner.RunResult, tmp_path: Path, samples: int
) -> None:
    plt.close("all")
    out = plot_run(_first(short_run, samples), tmp_path / "run.png")
    assert _is_png(out) and plt.get_fignums() == []


def test_an_all_nan_run_is_plotted(short_run: runner.RunResult, tmp_path: Path) -> None:
    """NaN COM, feet and balance points (a diverged simulation): still a PNG."""
    plt.close("all")
    nan = dataclasses.replace(
        short_run,
        com=np.full_like(short_run.com, np.nan),
        left_foot=np.full_like(short_run.left_foot, np.nan),
        right_foot=np.full_like(short_run.right_foot, np.nan),
        points={name: np.full_like(p, np.nan) for name, p in short_run.points.items()},
    )
    out = plot_run(nan, tmp_path / "nan.png")
    assert _is_png(out) and plt.get_fignums() == []


def test_the_figure_is_closed_when_saving_fails(
    short_run: runner.RunResult, tmp_path: Path
) -> None:
    """The PNG's directory cannot be made (a file is in the way): the OSError propagates
    and the figure does not leak (it was closed only after a successful save)."""
    plt.close("all")
    (tmp_path / "file").write_text("")
    with pytest.raises(OSError):
        plot_run(short_run, tmp_path / "file" / "run.png")
    assert plt.get_fignums() == []
