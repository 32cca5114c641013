"""Push campaign: bad command lines are refused before anything runs, failed series are
reported (stderr, exit status) with the JSON and plot of what ran, and Δv uses the mass of
the model the series ran on."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from balance_estimators.gait import campaign
from balance_estimators.gait.campaign import CampaignTask, SeriesResult, main, summarize, tasks_for

ROOT = Path(__file__).resolve().parents[2]


def _tiny(out: Path) -> list[str]:
    """One standing lean series at 3 N·s, 0.3 s: what every case below starts from."""
    return ["--out", str(out), "--directions", "1", "--references", "lean", "--conditions",
            "standing", "--impulses", "3", "--duration", "0.3", "--executor", "thread",
            "--workers", "1"]  # fmt: skip


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--impulses", "3,abc"], "--impulses"),
        (["--impulses", "3,-1"], "--impulses"),
        (["--impulses", "nan"], "--impulses"),
        (["--impulses", ","], "--impulses"),
        (["--impulses", "2000"], "--impulses"),  # 20 kN over 0.1 s: above the sim's limit
        (["--gait", "[1,2]"], "--gait must be a JSON object"),
        (["--gait", "{not json"], "--gait must be a JSON object"),
        (["--gait", '{"bogus_key": 1}'], "bogus_key"),
        (["--gait", '{"walk_reference": "nowhere"}'], "--gait"),
        (["--qp", '{"bogus_key": 1}'], "unknown QP parameters"),
        (["--qp", '{"com_kp": -1}'], "com_kp"),
        (["--qp", '{"com_kp": "fast"}'], "--qp"),
        (["--directions", "0"], "--directions must be ≥ 1"),
        (["--workers", "0"], "--workers must be ≥ 1"),
        (["--duration", "0"], "--duration"),
        (["--duration", "nan"], "--duration"),
        (["--walk-push-after", "-1"], "--walk-push-after"),
        (["--walk-speed", "inf"], "--walk-speed"),
    ],
)
def test_bad_arguments_are_refused_before_anything_runs(tmp_path, capsys, args, message):
    """Each is an argparse error (exit status 2) naming the option and what it expects; no
    series runs and nothing is written."""
    with pytest.raises(SystemExit) as exc:
        main(_tiny(tmp_path) + args)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "campaign.json").exists()


def test_a_bad_impulse_list_is_a_usage_error_not_a_traceback(tmp_path):
    """From the command line: exit status 2, the usage message, no traceback."""
    cmd = [sys.executable, "-m", "balance_estimators.gait.campaign", *_tiny(tmp_path),
           "--impulses", "3,abc"]  # fmt: skip
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert "--impulses" in p.stderr and "'abc'" in p.stderr


def test_failed_series_are_printed_and_make_the_exit_status_non_zero(tmp_path, capsys, monkeypatch):
    """A series that raises at run time (here: the real `run_series` with the 180° series
    made to raise, as a solver or simulator failure would) does not lose the campaign: the
    0° series runs for real and is in the JSON and the plot, the failed one is in the JSON
    with its error and printed on stderr with it, and the exit status is 1."""
    real = campaign.run_series

    def failing_at_180(task: CampaignTask) -> SeriesResult:
        if task.direction_deg == 180.0:
            raise RuntimeError("solver blew up")
        return real(task)

    monkeypatch.setattr(campaign, "run_series", failing_at_180)
    rc = main([*_tiny(tmp_path), "--directions", "2"])
    assert rc == 1
    err = capsys.readouterr().err
    assert "1 of 2 push series failed" in err
    line = next(x for x in err.splitlines() if x.strip().startswith("standing lean 180°"))
    assert "RuntimeError: solver blew up" in line
    assert not any(x.strip().startswith("standing lean 0°") for x in err.splitlines())
    cells = json.loads((tmp_path / "campaign.json").read_text())["largest_survived"]
    ok, failed = cells["standing"]["lean"]["0"], cells["standing"]["lean"]["180"]
    assert ok["error"] is None and ok["survived"] == [True] and ok["impulse_Ns"] == 3.0
    assert failed["error"] == "RuntimeError: solver blew up" and failed["survived"] == []
    assert (tmp_path / "campaign.png").stat().st_size > 0


def test_delta_v_uses_the_mass_of_the_model_each_series_ran_on():
    """Δv = J / m with m the mass of the task's model: 9 N·s is 0.3 m/s on a 30 kg biped and
    0.15 m/s on a 60 kg humanoid in the same summary; `tasks_for` sets the model."""
    assert {t.model for t in tasks_for([1.0], directions=2, model="humanoid")} == {"humanoid"}
    biped = CampaignTask("standing", "sfpe", 0.0, (9.0,))
    humanoid = CampaignTask("standing", "icp", 0.0, (9.0,), model="humanoid")
    results = [SeriesResult(t, (True,), (0,), 9.0) for t in (biped, humanoid)]
    out = summarize(results, mass={"biped": 30.0, "humanoid": 60.0})
    assert out["standing"]["sfpe"]["0"]["delta_v_mps"] == pytest.approx(0.3)
    assert out["standing"]["icp"]["0"]["delta_v_mps"] == pytest.approx(0.15)


def test_a_push_that_makes_the_simulation_unstable_is_that_impulses_fall(monkeypatch, capsys):
    """Injected instability (``Simulation.step`` is monkeypatched to fail as MuJoCo's
    bad-qacc check does, setting ``failure`` and raising SimError, at 0.35 s of the 6 N·s
    run): that impulse counts as a fall, said on stderr, and the full-grid series goes on
    with the next impulse (the series was lost); a SimError that is not an instability (no
    ``failure``: a refused push) still propagates."""
    from balance_estimators.errors import SimError
    from sim_bridge.sim import Simulation

    real = Simulation.step
    calls = {"J": 0.0}

    def step(self, n=1):  # type: ignore[no-untyped-def]
        if calls["J"] == 6.0 and self.time >= 0.35:
            self._failure = "injected: bad QACC"
            raise SimError("injected: the simulation is unstable (bad QACC)")
        return real(self, n)

    real_push = Simulation.apply_push

    def apply_push(self, body, force, *a, **k):  # type: ignore[no-untyped-def]
        calls["J"] = round(float(abs(force[0])) * 0.1, 6)
        return real_push(self, body, force, *a, **k)

    monkeypatch.setattr(Simulation, "step", step)
    monkeypatch.setattr(Simulation, "apply_push", apply_push)
    task = CampaignTask("standing", "lean", 0.0, (3.0, 6.0, 4.0), duration=0.6, full_grid=True)
    res = campaign.run_series(task)
    assert res.survived == (True, False, True) and res.error is None
    err = capsys.readouterr().err
    assert "standing lean 0° 6 N·s: counted as a fall: injected" in err

    def refused(self, n=1):  # type: ignore[no-untyped-def]
        raise SimError("push refused")

    monkeypatch.setattr(Simulation, "step", refused)
    with pytest.raises(SimError, match="push refused"):
        campaign.run_series(CampaignTask("standing", "lean", 0.0, (3.0,), duration=0.3))
