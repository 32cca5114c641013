"""scripts/humanoid_experiment.py: bad arguments are usage errors before anything runs, and a
run that raises does not lose the sweep (the others run, summary.json and the plots that can
be made are written, the exit status is 1).

The failing run is the real `run_disturbance` made to raise for one Δv (as a solver or
simulator failure would); every other run is real (0.05 s each)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import pytest
from script_module import load_script

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "humanoid_experiment.py"
FAILING_DV = 0.2


@pytest.fixture(scope="module")
def script() -> Iterator[ModuleType]:
    # Registered in sys.modules so that --workers > 1 (fork) finds its functions by name.
    yield load_script("humanoid_experiment", "humanoid_experiment_script")
    del sys.modules["humanoid_experiment_script"]


@pytest.fixture
def failing_stepping_run(script, monkeypatch):
    """The real run_disturbance, except that the stepping runs at FAILING_DV raise."""
    real = script.run_disturbance

    def run(dv, cfg):
        if dv == FAILING_DV and cfg.stepping:
            raise RuntimeError("solver blew up")
        return real(dv, cfg)

    monkeypatch.setattr(script, "run_disturbance", run)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--duration", "0"], "--duration must be a finite simulated time > 0 s"),
        (["--duration", "-1"], "--duration"),
        (["--duration", "nan"], "--duration"),
        (["--duration", "inf"], "--duration"),
        (["--workers", "0"], "--workers must be ≥ 1"),
        (["--disturbances", "0.1", "-0.2"], "--disturbances must be finite"),
        (["--disturbances", "nan"], "--disturbances"),
        (["--disturbances", "inf"], "--disturbances"),
    ],
)
def test_bad_arguments_are_usage_errors(script, tmp_path, capsys, args, message):
    with pytest.raises(SystemExit) as exc:
        script.main(["--out", str(tmp_path), "--no-plots", *args])
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "summary.json").exists()


def test_zero_duration_from_the_command_line_is_not_a_traceback(tmp_path):
    cmd = [sys.executable, str(SCRIPT), "--out", str(tmp_path), "--duration", "0"]
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr and "ConfigError" not in p.stderr
    assert "--duration must be a finite simulated time > 0 s; got 0.0" in p.stderr


def test_a_failing_run_does_not_lose_the_sweep(script, failing_stepping_run, tmp_path, capsys):
    """2 Δv × 4 controllers, the two stepping runs at 0.2 m/s raise: the six others are in
    summary.json with their outcomes and plotted, the failed ones are in it with their
    error and logged on stderr, the stepping thresholds count only the runs below 0.2, and
    the exit status is 1."""
    rc = script.main(["--disturbances", "0.1", str(FAILING_DV), "--duration", "0.05",
                      "--workers", "1", "--out", str(tmp_path)])  # fmt: skip
    assert rc == 1
    err = capsys.readouterr().err
    for label in ("com+step", "sfpe+step"):
        assert f"run {label} Δv = 0.2 m/s failed: RuntimeError: solver blew up" in err
    assert "2 of 8 runs failed" in err
    doc = json.loads((tmp_path / "summary.json").read_text())
    assert doc["failed_runs"] == 2 and len(doc["runs"]) == 8
    failed = [r for r in doc["runs"] if r["error"] is not None]
    assert {(r["reference"], r["stepping"], r["disturbance_mps"]) for r in failed} == {
        ("com", True, FAILING_DV),
        ("sfpe", True, FAILING_DV),
    }
    assert all(r["error"] == "RuntimeError: solver blew up" for r in failed)
    ran = [r for r in doc["runs"] if r["error"] is None]
    assert len(ran) == 6 and all(r["survived"] for r in ran)  # 0.05 s: nobody falls
    assert doc["mass_kg"] is not None and math.isfinite(doc["mass_kg"])
    assert doc["thresholds_mps"] == {"com": 0.2, "sfpe": 0.2, "com+step": 0.1, "sfpe+step": 0.1}
    assert doc["thresholds_cut_by_failed_run_mps"] == {"com+step": 0.2, "sfpe+step": 0.2}
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == sorted(
        [f"fig4_7_{c}_{dv}.png" for c in ("com", "sfpe") for dv in ("0.10", "0.20")]
        + ["fig4_7_com+step_0.10.png", "fig4_7_sfpe+step_0.10.png"]
        + ["fig4_9_0.10.png", "fig4_9_0.20.png"]
    )


def test_a_failing_run_in_a_worker_process_does_not_lose_the_sweep(
    script, failing_stepping_run, tmp_path, capsys
):
    """The same with --workers 2 (the failure raised in a worker process)."""
    rc = script.main(["--disturbances", str(FAILING_DV), "--duration", "0.05", "--workers",
                      "2", "--no-plots", "--out", str(tmp_path)])  # fmt: skip
    assert rc == 1
    assert "run sfpe+step Δv = 0.2 m/s failed: RuntimeError: solver blew up" in (
        capsys.readouterr().err
    )
    doc = json.loads((tmp_path / "summary.json").read_text())
    errors = [(r["reference"], r["stepping"], r["error"]) for r in doc["runs"]]
    assert errors == [
        ("com", False, None),
        ("sfpe", False, None),
        ("com", True, "RuntimeError: solver blew up"),
        ("sfpe", True, "RuntimeError: solver blew up"),
    ]
