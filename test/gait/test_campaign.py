"""Push campaign: grid construction, summary arithmetic and one end-to-end run of main()."""

from __future__ import annotations

import dataclasses
import json

import pytest

from balance_estimators.gait.campaign import (
    CampaignTask,
    SeriesResult,
    main,
    summarize,
    tasks_for,
)


def test_grid_has_one_series_per_condition_reference_and_direction():
    """8 directions × 4 references × 2 conditions = 64 series, directions 45° apart."""
    tasks = tasks_for([6.0, 3.0], directions=8)
    assert len(tasks) == 64
    assert sorted({t.direction_deg for t in tasks}) == [45.0 * k for k in range(8)]
    assert all(t.impulses == (3.0, 6.0) for t in tasks)


def test_summary_reports_impulse_and_delta_v():
    """Δv = J / m: 9 N·s on a 30 kg robot is 0.3 m/s."""
    task = CampaignTask("standing", "sfpe", 90.0, (3.0, 6.0, 9.0, 12.0))
    res = SeriesResult(task, (True, True, True, False), (0, 0, 1, 1), 9.0)
    out = summarize([res], mass=30.0)
    cell = out["standing"]["sfpe"]["90"]
    assert cell["impulse_Ns"] == 9.0
    assert cell["delta_v_mps"] == pytest.approx(0.3)
    assert cell["survived"] == [True, True, True, False]


def test_main_runs_a_tiny_campaign_and_writes_json_and_plot(tmp_path):
    """One direction, leaning only, 3 N·s (Δv ≈ 0.1 m/s): survived; JSON and PNG written."""
    rc = main(
        [
            "--out", str(tmp_path), "--impulses", "3", "--directions", "1",
            "--references", "lean", "--conditions", "standing", "--duration", "1.5",
            "--executor", "thread", "--workers", "1",
        ]
    )  # fmt: skip
    assert rc == 0
    doc = json.loads((tmp_path / "campaign.json").read_text())
    cell = doc["largest_survived"]["standing"]["lean"]["0"]
    assert cell["impulse_Ns"] == 3.0
    assert (tmp_path / "campaign.png").stat().st_size > 0


def test_main_prints_the_landing_errors_of_a_walking_campaign(tmp_path, capsys):
    """A walking series steps, so the summary also gives the worst landing error (cm)."""
    rc = main(
        [
            "--out", str(tmp_path), "--impulses", "1", "--directions", "1",
            "--references", "icp", "--conditions", "walking", "--walk-speed", "0.1",
            "--walk-push-after", "2", "--duration", "1", "--executor", "thread",
            "--workers", "1",
        ]
    )  # fmt: skip
    assert rc == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if "landing error" in x)
    worst = float(line.split("worst ")[1].split(" cm")[0])
    doc = json.loads((tmp_path / "campaign.json").read_text())
    (recorded,) = doc["largest_survived"]["walking"]["icp"]["0"]["max_landing_error_m"]
    assert worst == pytest.approx(100 * recorded, abs=0.05)


def test_full_grid_tries_every_impulse_after_a_fall():
    """Leaning only from behind at 3, 14, 16 N·s: the series stops at the first fall (14);
    with full_grid it also tries 16, and the largest survived is still the one before the
    first fall. at_rest is recorded per impulse tried (never at rest after a fall)."""
    from balance_estimators.gait.campaign import run_series

    stop = run_series(CampaignTask("standing", "lean", 0.0, (3.0, 14.0, 16.0), duration=1.5))
    full = run_series(
        CampaignTask("standing", "lean", 0.0, (3.0, 14.0, 16.0), duration=1.5, full_grid=True)
    )
    assert stop.survived == (True, False)
    assert full.survived == (True, False, False)
    assert stop.largest_survived == full.largest_survived == 3.0
    assert len(full.at_rest) == 3 and not any(full.at_rest[1:])


def test_walking_push_time_is_a_task_field_and_moves_the_push():
    """``walk_push_after`` reaches every task, and a walking series pushes at the first Swing
    entry after it: with 2 s and 1 s after the push the run lasts 3 s, and a series only
    counts as survived when its push was applied (here in steady walking, 2–3 s)."""
    from balance_estimators.gait.campaign import run_series

    tasks = tasks_for([1.0], directions=2, references=["icp"], conditions=["walking"],
                      walk_speed=0.1, walk_push_after=2.0)  # fmt: skip
    assert [t.walk_push_after for t in tasks] == [2.0, 2.0]
    res = run_series(dataclasses.replace(tasks[1], duration=1.0))  # 180°: from the front
    assert res.survived == (True,)
    (t_push,) = res.pushed_at
    assert t_push is not None and 2.0 <= t_push < 3.0


@pytest.mark.parametrize(
    ("field", "default", "other"),
    [("swing_leg", "moving", "locked"), ("walking_swing_leg", "lateral,sfpe=locked", "")],
)
def test_swing_leg_models_are_task_fields_and_command_line_choices(
    tmp_path, capsys, field, default, other
):
    """``--swing-leg`` (default "moving", the thesis) and ``--walking-swing-leg`` (the points
    the gait walks on: default "lateral,sfpe=locked", suite.WALKING_SWING_LEG, as
    config/estimator.yaml; "" = swing_leg's) reach every task; an unknown value is refused
    with the choices."""
    from balance_estimators.suite import WALKING_SWING_LEG

    assert CampaignTask("walking", "icp", 0.0, (1.0,)).walking_swing_leg == WALKING_SWING_LEG
    assert {getattr(t, field) for t in tasks_for([1.0], directions=2)} == {default}
    tasks = tasks_for([1.0], directions=2, references=["icp"], **{field: other})
    assert {getattr(t, field) for t in tasks} == {other}
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--" + field.replace("_", "-"), "frozen"])
    assert "moving" in capsys.readouterr().err


def test_walking_series_can_push_during_a_chosen_foot_s_swing():
    """``walk_swing_foot`` pushes at the first Swing of that foot after ``walk_push_after``,
    and every walking series records which foot was swinging: left and right pushes from
    the same time land in consecutive swings (different times), each in the foot asked for;
    "any" takes whichever comes first, the earlier of the two."""
    from balance_estimators.gait.campaign import run_series

    base = CampaignTask("walking", "icp", 0.0, (1.0,), duration=1.0, walk_speed=0.1,
                        walk_push_after=2.0)  # fmt: skip
    runs = {
        foot: run_series(dataclasses.replace(base, walk_swing_foot=foot))
        for foot in ("any", "left", "right")
    }
    assert runs["left"].pushed_swing_foot == ("left",)
    assert runs["right"].pushed_swing_foot == ("right",)
    t = {foot: r.pushed_at[0] for foot, r in runs.items()}
    assert all(v is not None and v >= 2.0 for v in t.values())
    assert t["left"] != t["right"]
    assert t["any"] == min(t["left"], t["right"])  # type: ignore[type-var]
    first = min(("left", "right"), key=t.__getitem__)
    assert runs["any"].pushed_swing_foot == (first,)
    doc = summarize([runs["left"]], mass=30.0)
    assert doc["walking"]["icp"]["0"]["pushed_swing_foot"] == ["left"]
    # and the worst landing error of each run's steps (a few cm at most walking at 0.1 m/s)
    (worst,) = doc["walking"]["icp"]["0"]["max_landing_error_m"]
    assert worst is not None and 0.0 <= worst < 0.05


def test_walking_push_delay_moves_the_push_later_in_the_same_swing():
    """``walk_push_delay`` starts the push that long after the Swing entry: 0.06 s later
    than the undelayed push (within one 5 ms tick), in the same foot's flight (the foot
    still in the air: Swing has ended, it drops)."""
    from balance_estimators.gait.campaign import run_series

    base = CampaignTask("walking", "icp", 180.0, (1.0,), duration=1.0, walk_speed=0.1,
                        walk_push_after=2.0, walk_swing_foot="left")  # fmt: skip
    now = run_series(base)
    later = run_series(dataclasses.replace(base, walk_push_delay=0.06))
    (t0,), (t1,) = now.pushed_at, later.pushed_at
    assert t0 is not None and t1 is not None
    assert t1 - t0 == pytest.approx(0.06, abs=0.005)
    assert now.pushed_swing_foot == later.pushed_swing_foot == ("left",)
    assert now.survived == later.survived == (True,)


@pytest.mark.parametrize("delay", ["-0.01", "nan"])
def test_main_refuses_a_negative_push_delay(tmp_path, capsys, delay):
    """--walk-push-delay below 0 (or NaN) is refused before anything runs."""
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--conditions", "walking", "--walk-push-delay", delay])
    assert "--walk-push-delay must be a time" in capsys.readouterr().err
    assert not (tmp_path / "campaign.json").exists()


def test_walking_series_can_walk_sideways():
    """``walk_lateral_speed`` reaches the tasks and the run's cmd_vel: walking to the left at
    0.1 m/s (``walk_speed`` 0), a 3 N·s push from the right in the first swing after 2 s is
    applied mid-swing and survived."""
    from balance_estimators.gait.campaign import run_series

    (task,) = tasks_for([3.0], directions=1, references=["icp"], conditions=["walking"],
                        walk_speed=0.0, walk_lateral_speed=0.1, walk_push_after=2.0)  # fmt: skip
    assert task.walk_lateral_speed == 0.1
    res = run_series(dataclasses.replace(task, direction_deg=270.0, duration=1.5))
    assert res.survived == (True,) and res.error is None
    (t_push,) = res.pushed_at
    assert t_push is not None and t_push >= 2.0
    assert res.pushed_swing_foot[0] in ("left", "right")
    assert res.steps[0] >= 4  # it walked: the sideways walk starts stepping at about 1.2 s
