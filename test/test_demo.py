"""`make demo` (balance_estimators.demo): the quick simulation demo and the --states mode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from balance_estimators import demo


def test_quick_demo_writes_a_bag_a_plot_and_a_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--quick: exit code 0; bags/demo_<timestamp>/ holds the MCAP bag (metadata.yaml and a
    non-empty .mcap) and demo.png; the summary table has one row per push, a line for each
    walk (ahead, then sideways: both stay up) and the paths."""
    assert demo.main(["--quick", "--out", str(tmp_path)]) == 0
    (bag,) = tmp_path.glob("demo_*")
    mcaps = list(bag.glob("*.mcap"))
    assert (bag / "metadata.yaml").is_file() and len(mcaps) == 1 and mcaps[0].stat().st_size > 0
    assert (bag / "demo.png").stat().st_size > 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if "N·s" in line and "°" in line]
    assert len(rows) == len(demo.pushes_for(quick=True))
    assert str(mcaps[0]) in out and str(bag / "demo.png") in out
    walks = [line for line in out.splitlines() if line.startswith("walking")]
    assert [w.split(" at ")[0] for w in walks] == ["walking", "walking sideways (left)"]
    assert "m along x, stayed up" in walks[0] and "m along y, stayed up" in walks[1]
    assert "footsteps landed" in out and "from where the gait sent them" in out


def test_landing_summary_gives_the_median_and_the_worst_in_cm() -> None:
    errors = np.array([[0.01, 0.0], [0.0, -0.03], [np.nan, np.nan], [0.02, 0.0]])
    text = demo.landing_summary(errors)
    assert "2.0 cm (median; worst 3.0 cm)" in text and "over 3 steps" in text
    assert demo.landing_summary(np.zeros((0, 2))) == "footsteps: none landed"


def test_states_mode_prints_every_estimator(capsys: pytest.CaptureFixture[str]) -> None:
    """--states: the estimator suite on the bundled states, every estimator listed."""
    assert demo.main(["--states"]) == 0
    out = capsys.readouterr().out
    for name in ("icp", "dcm", "fpe3d", "gfpe", "sfpe"):
        assert f"   {name} " in out
