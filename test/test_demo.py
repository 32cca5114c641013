"""`make demo` (balance_estimators.demo): the quick simulation demo and the --states mode,
and what it does with an error during the run or a bad argument (review item 3)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from balance_estimators import demo
from balance_estimators.bags.simrecord import SimBagRecorder
from balance_estimators.errors import SimError
from sim_bridge.sim import Simulation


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


# ------------------------------------------------------------------ an error during the run


def _fail_step_at(monkeypatch: pytest.MonkeyPatch, step: int) -> None:
    """Make ``Simulation.step`` raise SimError once the simulation is at physics step `step`
    (an injected failure: the real physics are stable)."""
    original = Simulation.step

    def step_or_fail(self: Simulation, n: int = 1) -> None:
        if self.step_count >= step:
            raise SimError("injected: simulation went unstable")
        original(self, n)

    monkeypatch.setattr(Simulation, "step", step_or_fail)


def _one_bag(out: Path) -> tuple[Path, dict[str, str]]:
    """The demo's bag directory under `out` (closed: metadata.yaml written) and its
    custom data."""
    (bag,) = out.glob("demo_*")
    (mcap,) = bag.glob("*.mcap")
    assert mcap.stat().st_size > 0
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    return bag, meta["rosbag2_bagfile_information"]["custom_data"]


def _table(out: str) -> list[str]:
    return [line for line in out.splitlines() if "N·s" in line and "°" in line]


def _stderr_lines(err: str) -> list[str]:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines


def test_an_error_during_the_walk_keeps_the_pushes_closes_the_bag_and_exits_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Injected failure (the simulation step is monkeypatched to raise SimError from 7.5 s,
    during the first walk, both pushes absorbed): the table still shows both pushes
    survived, the first walk says where it stopped and the second was not run, the bag is
    closed with the error in its custom data, the plot is written, the error is one line on
    stderr and main returns 1 (before the fix: only the header, then the SimError
    propagated)."""
    _fail_step_at(monkeypatch, 7500)
    assert demo.main(["--quick", "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    rows = _table(captured.out)
    assert len(rows) == 2 and all(r.endswith("  yes") for r in rows)
    assert "1 step, 1 back" in rows[1]
    walks = [line for line in captured.out.splitlines() if line.startswith("walking")]
    assert "stopped by an error at t = 7.50 s" in walks[0]
    assert "not run" in walks[1]
    assert "outcome: stopped by an error at t = 7.50 s" in captured.out
    (line,) = _stderr_lines(captured.err)
    assert "stopped at t = 7.50 s" in line and "SimError: injected" in line
    bag, custom = _one_bag(tmp_path)
    assert custom["demo_error"] == "SimError: injected: simulation went unstable"
    assert custom["demo_error_time"] == "7.500" and "gait_survived" not in custom
    assert (bag / "demo.png").stat().st_size > 0
    assert str(bag / "demo.png") in captured.out


def test_an_error_before_the_first_push_marks_every_row_not_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Injected failure (the simulation step is monkeypatched to raise SimError from 0.2 s,
    before the first push at 0.5 s): every push row and both walks are "not run", exit 1."""
    _fail_step_at(monkeypatch, 200)
    assert demo.main(["--quick", "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    rows = _table(captured.out)
    assert len(rows) == 2 and all(r.endswith("not run") for r in rows)
    walks = [line for line in captured.out.splitlines() if line.startswith("walking")]
    assert len(walks) == 2 and all("not run" in w for w in walks)
    assert "t = 0.20 s: SimError" in _stderr_lines(captured.err)[0]
    _one_bag(tmp_path)


def test_a_bag_write_error_during_the_run_is_reported_like_a_sim_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Injected failure (the recorder callback, called inside the simulation step, is
    monkeypatched to raise OSError ENOSPC on its 500th call, t = 1.0 s, after the first
    push): the first push is in the table, the run stops there, exit 1, one line."""
    original: Callable[..., Any] = SimBagRecorder.__call__
    calls = {"n": 0}

    def record_or_fail(self: SimBagRecorder, sim: Simulation) -> None:
        calls["n"] += 1
        if calls["n"] == 500:
            raise OSError(28, "No space left on device")
        original(self, sim)

    monkeypatch.setattr(SimBagRecorder, "__call__", record_or_fail)
    assert demo.main(["--quick", "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    rows = _table(captured.out)
    assert rows[0].endswith("error at t = 1.00 s") and rows[1].endswith("not run")
    assert "No space left on device" in _stderr_lines(captured.err)[0]
    _one_bag(tmp_path)


def test_an_error_before_the_run_has_a_result_still_closes_the_bag(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Injected failure (``Simulation.apply_push`` is monkeypatched to raise SimError: the
    runner schedules the pushes before its first tick, outside a step): no result, so no
    table, but the bag is closed, its path printed, one line on stderr, exit 1."""

    def refuse(self: Simulation, *args: Any, **kwargs: Any) -> None:
        raise SimError("injected: push refused")

    monkeypatch.setattr(Simulation, "apply_push", refuse)
    assert demo.main(["--quick", "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert not _table(captured.out)
    (line,) = _stderr_lines(captured.err)
    assert "before it produced a result: SimError: injected: push refused" in line
    bag, custom = _one_bag(tmp_path)
    assert str(bag) in captured.out and custom["demo_error"].startswith("SimError")


# ------------------------------------------------------------------ bad arguments: exit 2


@pytest.mark.parametrize("kind", ["inside /dev/null", "a file"])
def test_an_out_that_cannot_be_a_directory_exits_2_before_simulating(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str
) -> None:
    """--out /dev/null/x (was a BagError traceback after the simulation was set up) or an
    existing file: one line naming --out and what was expected, exit 2, nothing run."""
    out = Path("/dev/null/x")
    if kind == "a file":
        out = tmp_path / "file"
        out.write_text("")
    assert demo.main(["--quick", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    (line,) = _stderr_lines(captured.err)
    assert line.startswith(f"balance-demo: --out {out}: expected a directory")
    assert "not a directory" in line and captured.out == ""


def test_a_missing_out_directory_is_created(tmp_path: Path) -> None:
    assert demo._unwritable(tmp_path / "a" / "b") is None and (tmp_path / "a" / "b").is_dir()


BAD_STATES = {
    "missing": (None, "no such file or directory"),
    "not a mapping": ("- 1\n- 2\n", "expected a YAML mapping with model, keyframe and states"),
    "not YAML": ("model: [\n", "not YAML"),
    "unknown model": (
        "model: nope\nkeyframe: standing\nstates: [{name: a, linear: [0, 0, 0], "
        "angular: [0, 0, 0]}]\n",
        "model 'nope': no such model",
    ),
    "unknown keyframe": (
        "model: biped\nkeyframe: nope\nstates: [{name: a, linear: [0, 0, 0], "
        "angular: [0, 0, 0]}]\n",
        "keyframe 'nope': the model 'biped' has no such keyframe",
    ),
    "short vector": (
        "model: biped\nkeyframe: standing\nstates: [{name: a, linear: [0, 0], "
        "angular: [0, 0, 0]}]\n",
        "state 1: expected {name, linear: [vx, vy, vz], angular: [wx, wy, wz]}",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_STATES))
def test_a_bad_states_file_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], case: str
) -> None:
    """--states FILE missing (was a FileNotFoundError traceback) or malformed: one line
    naming the file and what was expected, exit 2."""
    text, expected = BAD_STATES[case]
    path = tmp_path / "states.yaml"
    if text is not None:
        path.write_text(text)
    assert demo.main(["--states", str(path)]) == 2
    captured = capsys.readouterr()
    (line,) = _stderr_lines(captured.err)
    assert line.startswith(f"balance-demo: --states {path}: ") and expected in line
    assert captured.out == ""
