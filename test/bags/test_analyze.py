"""Offline analysis (balance-analyze) on the sample bags and on damaged or partial bags."""

from __future__ import annotations

import csv
import dataclasses
import functools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from script_module import load_script

from balance_estimators.bags.analyze import (
    AnalysisOptions,
    BagAnalysis,
    PushOutcome,
    analyze_bag,
    analyze_recording,
    main,
    to_json,
)
from balance_estimators.bags.errors import MissingTopicError
from balance_estimators.bags.events import foot_events
from balance_estimators.bags.reader import BagReader
from balance_estimators.bags.recorder import BagRecorder
from balance_estimators.bags.recording import load_recording
from balance_estimators.bags.writer import BagWriter
from balance_estimators.robot import load_robot, state_from_joint_state
from balance_estimators.suite import ESTIMATORS
from balance_estimators.support_polygon import sole_points_from_mjcf

ROOT = Path(__file__).resolve().parents[2]
BAGS = ROOT / "bags"
NO_PLOTS = AnalysisOptions(plots=False)
WALK_SURVIVED = (
    "gait_walk_push_forward_4Ns",
    "gait_walk_push_backward_3Ns",
    "gait_walk_push_left_4Ns",
    "gait_walk_push_right_6Ns",
)
WALK_PUSHED = (*WALK_SURVIVED, "gait_walk_push_left_10Ns_fall")


@functools.cache
def _analyze(name: str) -> BagAnalysis:
    return analyze_bag(BAGS / name, NO_PLOTS)


def _expected_first_flag(analysis: BagAnalysis, p: PushOutcome, e: int) -> float | None:
    """When estimator ``e`` raised the step_needed flag for push ``p``, from the raising
    edges of the recomputed estimates: the raising of the flag that is up at the last state
    before the push (negative: raised before it), else the first raising from the push
    start to the end of its window; s after the push start."""
    assert analysis.recording is not None and analysis.estimates is not None
    stamps = analysis.recording.stamps_ns
    up = analysis.estimates.step_needed[:, e] & analysis.estimates.valid[:, e]
    rising = np.flatnonzero(up & ~np.r_[False, up[:-1]])
    first = int(np.searchsorted(stamps, p.push.start_ns))
    if first > 0 and up[first - 1]:
        raised = int(rising[rising < first][-1])
    else:
        later = rising[(rising >= first) & (stamps[rising] < p.window_end_ns)]
        if later.size == 0:
            return None
        raised = int(later[0])
    return float((stamps[raised] - p.push.start_ns) * 1e-9)


def _copy_without(src: Path, dst: Path, topics: set[str]) -> Path:
    """Re-write a bag without some topics (raw CDR forwarded, as a recorder node would)."""
    reader = BagReader(src)
    with BagWriter(dst, custom_data=reader.custom_data) as writer:
        for m in reader.messages(raw=True):
            if m.topic not in topics:
                writer.write_raw(m.topic, m.msgtype, m.stamp_ns, m.msg)
    return dst


def test_small_push_is_found_with_its_direction_and_impulse() -> None:
    """stand_push_forward_small: one 5 N·s push towards +x at 0.5 s, absorbed (no fall)."""
    analysis = _analyze("stand_push_forward_small")
    assert analysis.push_source == "sim"
    (p,) = analysis.pushes
    np.testing.assert_allclose(p.push.impulse, [5.0, 0.0, 0.0], atol=1e-9)
    assert p.push.direction_deg == pytest.approx(0.0, abs=1e-6)
    assert (p.push.start_ns - analysis.t0_ns) * 1e-9 == pytest.approx(0.5)
    assert p.recovered and p.outcome == "leaned" and analysis.fall_ns is None


def test_push_sequence_directions_and_impulses() -> None:
    """stand_push_sequence: three pushes towards 45°, 180° and −90° with |J| 4.95, 4, 7 N·s."""
    pushes = _analyze("stand_push_sequence").pushes
    assert [round(p.push.direction_deg) for p in pushes] == [45, 180, -90]
    got = [p.push.horizontal_impulse for p in pushes]
    np.testing.assert_allclose(got, [3.5 * math.sqrt(2), 4.0, 7.0], rtol=1e-9)
    assert all(p.recovered for p in pushes)


def test_fall_bag_is_reported_as_a_fall_with_warnings_before_it() -> None:
    """stand_push_forward_fall: a fall after the push; every estimator flagged step_needed
    before the pelvis dropped (positive lead to the fall), all but the GFPE after the push:
    the GFPE's flag is up, on and off, while the robot stands still before the push (its
    first_flag is when that flag was raised, before the push)."""
    analysis = _analyze("stand_push_forward_fall")
    (p,) = analysis.pushes
    assert p.outcome == "fell" and not p.recovered
    assert analysis.fall_ns is not None and analysis.fall_ns > p.push.start_ns
    for e in p.estimators:
        assert e.first_flag is not None, e.name
        assert (e.first_flag < 0.0) == (e.name == "gfpe"), e.name
        assert e.lead_to_fall is not None and e.lead_to_fall > 0.2, e.name


@pytest.mark.parametrize(
    "name",
    [
        "stand_push_forward_small",
        "stand_push_sequence",
        "stand_push_forward_fall",
        "gait_push_forward_11Ns",
        "gait_push_forward_20Ns_fall",
    ],
)
def test_first_flag_is_the_raising_of_step_needed(name: str) -> None:
    """Each estimator's first_flag is a raising edge of its recomputed step_needed: the one
    of the flag up at the push start (negative time) or the first one after it. A flag
    already up before the push is never reported as raised at the push start."""
    analysis = _analyze(name)
    for p in analysis.pushes:
        for e, outcome in enumerate(p.estimators):
            want = _expected_first_flag(analysis, p, e)
            if want is None:
                assert outcome.first_flag is None, outcome.name
            else:
                assert outcome.first_flag == pytest.approx(want, abs=1e-9), outcome.name


def test_flag_up_before_the_push_keeps_its_raising_time() -> None:
    """A step_needed flag raised 0.1 s before a push, dropped 0.05 s after it and raised
    again 0.3 s after it is reported at −0.1 s (not at the push start, as if the push had
    raised it), with the lead times counted from there; raised only at +0.3 s it is
    reported at +0.3 s."""
    analysis = _analyze("stand_push_forward_small")
    rec, batch = analysis.recording, analysis.estimates
    assert rec is not None and batch is not None
    (p,) = analysis.pushes
    t = (rec.stamps_ns - p.push.start_ns) * 1e-9
    e = 0  # icp
    assert not batch.step_needed[:, e].any()  # this small push raises no ICP flag
    valid = batch.valid.copy()
    valid[:, e] = True
    for raised_before, want in ((True, -0.1), (False, 0.3)):
        step = batch.step_needed.copy()
        step[:, e] = (t >= 0.3) | ((t >= -0.1) & (t < 0.05) & raised_before)
        modified = dataclasses.replace(batch, step_needed=step, valid=valid)
        (got,), _ = analyze_recording(rec, modified, [p.push])
        icp = got.estimators[e]
        assert icp.first_flag == pytest.approx(want, abs=0.002)
        assert icp.lead_to_liftoff is None and icp.lead_to_fall is None  # no step, no fall


def test_pushes_from_momentum_without_ground_truth(tmp_path: Path) -> None:
    """Without /sim/push, the momentum balance finds the same pushes (|J| within 2 %, 2°)."""
    bag = _copy_without(BAGS / "stand_push_sequence", tmp_path / "nopush", {"/sim/push"})
    analysis = analyze_bag(bag, NO_PLOTS)
    truth = _analyze("stand_push_sequence")
    assert analysis.push_source == "momentum"
    assert len(analysis.pushes) == len(truth.pushes) == 3
    for got, want in zip(analysis.pushes, truth.pushes, strict=True):
        assert got.push.horizontal_impulse == pytest.approx(want.push.horizontal_impulse, rel=0.02)
        assert got.push.direction_deg == pytest.approx(want.push.direction_deg, abs=2.0)
        assert abs(got.push.start_ns - want.push.start_ns) <= 4_000_000


def test_batched_state_conversion_matches_the_single_state_one() -> None:
    """states_from_recording rows equal balance_estimators.robot.state_from_joint_state."""
    from balance_estimators.bags.analyze import states_from_recording

    rec = load_recording(BAGS / "stand_push_lateral_small")
    robot = load_robot(BAGS.parent / "sim_bridge" / "models" / "biped.xml")
    Q, V = states_from_recording(robot, rec)
    for i in (0, 250, len(rec) - 1):
        one = state_from_joint_state(
            robot,
            rec.joint_names,
            rec.joint_positions[i],
            rec.joint_velocities[i],
            rec.base_position[i],
            rec.base_orientation[i],
            rec.base_linear_velocity[i],
            rec.base_angular_velocity[i],
        )
        np.testing.assert_allclose(Q[i], one.q, atol=1e-12)
        np.testing.assert_allclose(V[i], one.v, atol=1e-12)


def test_truncated_bag_still_gives_results_for_its_readable_part(tmp_path: Path) -> None:
    """Cutting a bag's MCAP file: the states before the cut are analysed, the cut is named."""
    bag = _copy_without(BAGS / "stand_push_forward_fall", tmp_path / "cut", set())
    mcap = bag / "cut_0.mcap"
    data = mcap.read_bytes()
    mcap.write_bytes(data[: int(len(data) * 0.7)])
    full = _analyze("stand_push_forward_fall")
    analysis = analyze_bag(bag, NO_PLOTS)
    assert 0 < analysis.states < full.states
    assert len(analysis.pushes) == 1
    assert any("cut_0.mcap" in p and "truncated" in p for p in analysis.problems)


def test_missing_topics_raise_a_clear_error(tmp_path: Path) -> None:
    """A bag without /base_odom and /foot_contacts: MissingTopicError naming file and topics."""
    bag = _copy_without(
        BAGS / "stand_push_forward_small", tmp_path / "partial", {"/base_odom", "/foot_contacts"}
    )
    with pytest.raises(MissingTopicError) as info:
        analyze_bag(bag, NO_PLOTS)
    text = str(info.value)
    assert "partial" in text and "/base_odom" in text and "/foot_contacts" in text
    assert "/joint_states" in text  # says what the bag does hold


def test_cli_reports_errors_without_traceback_and_exit_codes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """CLI: an unreadable bag is an 'error:' line (no traceback); exit 1 only if none was
    readable; results of readable bags are still written, and the JSON lists the failures."""
    bogus = tmp_path / "bogus.mcap"
    bogus.write_bytes(b"\x00" * 100)
    empty = tmp_path / "empty"
    BagRecorder(empty).close()
    out = tmp_path / "out"
    assert main([str(bogus), str(empty), "-o", str(out), "--no-plots"]) == 1
    err = capsys.readouterr().err
    assert "error:" in err and "bogus.mcap" in err and "Traceback" not in err
    good = BAGS / "stand_push_forward_small"
    assert main([str(bogus), str(good), "-o", str(out), "--no-plots"]) == 0
    doc = json.loads((out / "analysis.json").read_text())
    assert [b["bag"] for b in doc["bags"]] == [str(good)]
    assert doc["unreadable"][0]["bag"] == str(bogus)


def test_cli_writes_table_csv_json_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """balance-analyze writes a table, one CSV row per push and estimator, JSON and PNGs."""
    bag = BAGS / "stand_push_forward_fall"
    assert main([str(bag), "-o", str(tmp_path)]) == 0
    table = capsys.readouterr().out
    assert "fell" in table and "sfpe" in table
    with (tmp_path / "analysis.csv").open() as stream:
        rows = list(csv.DictReader(stream))
    assert [r["estimator"] for r in rows] == list(ESTIMATORS)
    assert all(r["outcome"] == "fell" for r in rows)
    doc = json.loads((tmp_path / "analysis.json").read_text())
    assert doc["bags"][0]["fall_s"] is not None
    for png in ("stand_push_forward_fall_points.png", "stand_push_forward_fall_topdown.png"):
        assert (tmp_path / png).stat().st_size > 10_000


def test_two_bags_of_the_same_name_get_their_own_plots(tmp_path: Path) -> None:
    """Bags called "run" in two directories: four PNGs, run_* and run_2_*, none overwritten."""
    src = BAGS / "stand_push_forward_small"
    first = _copy_without(src, tmp_path / "a" / "run", set())
    second = _copy_without(src, tmp_path / "b" / "run", set())
    out = tmp_path / "out"
    assert main([str(first), str(second), "-o", str(out), "--no-progress"]) == 0
    names = sorted(p.name for p in out.glob("*.png"))
    assert names == ["run_2_points.png", "run_2_topdown.png", "run_points.png", "run_topdown.png"]


def test_a_joint_state_lacking_joints_is_skipped_not_fatal(tmp_path: Path) -> None:
    """One /joint_states message with a subset of the joints among 1500: the other states
    are analysed, and the problems say one was skipped."""
    src = BAGS / "stand_push_forward_small"
    reader = BagReader(src)
    dst = tmp_path / "one_partial"
    with BagWriter(dst, custom_data=reader.custom_data) as writer:
        added = False
        for m in reader.messages(raw=True):
            writer.write_raw(m.topic, m.msgtype, m.stamp_ns, m.msg)
            if m.topic == "/joint_states" and not added and m.stamp_ns > 1_000_000_000:
                partial = {"name": ["left_hip_yaw"], "position": [0.0]}
                writer.write("/joint_states", m.msgtype, m.stamp_ns + 1, partial)
                added = True
    whole = analyze_bag(src, AnalysisOptions(plots=False))
    analysis = analyze_bag(dst, AnalysisOptions(plots=False))
    assert analysis.states == whole.states
    assert any("1 of" in p and "joint states lack" in p for p in analysis.problems)
    assert [round(p.push.direction_deg) for p in analysis.pushes] == [0]


def test_cli_goes_on_after_a_bag_it_did_not_foresee(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """An unexpected error in one bag (here injected) is an error line naming the bag and
    the exception; the next bag is analysed and the results are written."""
    import balance_estimators.bags.analyze as analyze_module

    real = analyze_module.analyze_bag

    def flaky(bag: Path, opts: AnalysisOptions) -> Any:
        if Path(bag).name == "broken":
            raise RuntimeError("something unforeseen")
        return real(bag, opts)

    monkeypatch.setattr(analyze_module, "analyze_bag", flaky)
    good = BAGS / "stand_push_forward_small"
    out = tmp_path / "out"
    assert main([str(tmp_path / "broken"), str(good), "-o", str(out), "--no-plots"]) == 0
    err = capsys.readouterr().err
    assert "broken: cannot be analysed (RuntimeError: something unforeseen)" in err
    doc = json.loads((out / "analysis.json").read_text())
    assert [b["bag"] for b in doc["bags"]] == [str(good)]
    assert doc["unreadable"][0]["bag"] == str(tmp_path / "broken")


def test_stepping_bag_has_step_needed_lead_times() -> None:
    """gait_push_forward_11Ns: the controller stepped and recovered; every estimator flagged
    step_needed after the push and before the lift-off, and predicted a step location."""
    (p,) = _analyze("gait_push_forward_11Ns").pushes
    assert p.outcome == "stepped" and p.recovered
    assert p.liftoff is not None and p.touchdown is not None and p.landing_point is not None
    for e in p.estimators:
        assert e.first_flag is not None and e.first_flag >= 0.0, e.name
        assert e.lead_to_liftoff is not None and e.lead_to_liftoff > 0.0, e.name
        assert e.step_error is not None and e.step_error < 0.5, e.name


@pytest.mark.parametrize(
    "name",
    [
        "gait_push_left_9Ns",
        "gait_push_forward_11Ns",
        "gait_push_forward_left_11Ns",
        "gait_push_forward_right_11Ns",
        "gait_push_forward_20Ns_fall",
        "gait_walk_no_push",
        *WALK_PUSHED,
    ],
)
def test_recovery_agrees_with_the_gait_runner(name: str) -> None:
    """The analysis' fall verdict (pelvis height) agrees with the gait runner's own
    (COM height / body contact) recorded in the bag's custom_data."""
    analysis = _analyze(name)
    runner_survived = BagReader(BAGS / name).custom_data["gait_survived"] == "true"
    assert all(p.recovered for p in analysis.pushes) == runner_survived
    assert (analysis.fall_ns is None) == runner_survived


GAIT_PUSHED = (
    "gait_push_left_9Ns",
    "gait_push_forward_11Ns",
    "gait_push_forward_left_11Ns",
    "gait_push_forward_right_11Ns",
    "gait_push_forward_20Ns_fall",
    *WALK_PUSHED,
)


def _gait_steps_ns(name: str) -> list[tuple[int, str]]:
    """The gait's own footsteps in a gait bag: (stamp, foot) of every entry of the recorded
    /gait/targets state machine into Lift or Swing (walking may go Push → Swing at once)."""
    steps: list[tuple[int, str]] = []
    previous = None
    for m in BagReader(BAGS / name).messages(["/gait/targets"]):
        state = m.msg.state
        if state in ("Lift", "Swing") and previous not in ("Lift", "Swing"):
            steps.append((m.stamp_ns, ("left_foot", "right_foot")[m.msg.swing_foot - 1]))
        previous = state
    return steps


@pytest.mark.parametrize("name", GAIT_PUSHED)
def test_step_or_no_step_per_push_is_the_gaits(name: str) -> None:
    """Per push, the analysis (from /foot_contacts and the recorded states only) says a foot
    lifted exactly when the gait took a footstep (/gait/targets, the ground truth of these
    bags) between the push and the next push / the end / the fall, with the gait's foot,
    from 0.2 s before the gait's Lift (an unloaded foot leaves the ground before the state
    machine lifts it) to 50 ms after it. With the contact flags alone an unloaded foot was a
    step: gait_walk_push_left_10Ns_fall's right foot, up 4 mm for 0.2 s while the gait
    stepped with the left."""
    analysis = _analyze(name)
    steps = _gait_steps_ns(name)
    assert analysis.pushes
    for p in analysis.pushes:
        end = p.window_end_ns if p.fall_ns is None else min(p.window_end_ns, p.fall_ns)
        taken = [(t, foot) for t, foot in steps if p.push.start_ns <= t < end]
        assert (p.liftoff is not None) == bool(taken), (p.liftoff, taken)
        assert p.outcome == ("fell" if p.fall_ns is not None else "stepped" if taken else "leaned")
        if p.liftoff is not None:
            t, foot = taken[0]
            assert p.liftoff.foot == foot
            assert -0.2 <= (p.liftoff.stamp_ns - t) * 1e-9 <= 0.05


def test_an_unloaded_foot_that_stays_on_the_ground_is_no_step(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """gait_push_left_9Ns (the gait leaned, no step) with the right foot's contact flag and
    force dropped from 0.528 s to 0.736 s, as in a regeneration of that bag where the pushed
    robot unloaded the foot (it rose 2.4 mm): still "leaned", since the recorded joint states
    keep the sole on the ground (it rises < 1 mm); the flags alone (liftoff_clearance 0) call
    it a step at the contact loss."""
    import balance_estimators.bags.analyze as analyze_module

    rec = load_recording(BAGS / "gait_push_left_9Ns")
    t = rec.stamps_ns * 1e-9
    lost = (t >= 0.528) & (t < 0.736)
    contact = rec.in_contact.copy()
    contact[lost, 1] = False
    force = rec.contact_force.copy()
    force[lost, 1] = 0.0
    unloaded = dataclasses.replace(rec, in_contact=contact, contact_force=force)
    monkeypatch.setattr(analyze_module, "load_recording", lambda *_a, **_k: unloaded)
    (p,) = analyze_bag(BAGS / "gait_push_left_9Ns", NO_PLOTS).pushes
    assert p.outcome == "leaned" and p.liftoff is None and p.recovered
    assert all(e.lead_to_liftoff is None and e.step_error is None for e in p.estimators)
    flags_only = AnalysisOptions(plots=False, liftoff_clearance=0.0)
    (q,) = analyze_bag(BAGS / "gait_push_left_9Ns", flags_only).pushes
    assert q.outcome == "stepped" and q.liftoff is not None
    assert (q.liftoff.foot, q.liftoff.index) == ("right_foot", int(np.flatnonzero(lost)[0]))


def test_two_worker_processes_give_the_same_estimates() -> None:
    """Splitting the states over 2 worker processes changes nothing in the results."""
    bag = BAGS / "stand_push_sequence"
    one = analyze_bag(bag, AnalysisOptions(plots=False, workers=1))
    two = analyze_bag(bag, AnalysisOptions(plots=False, workers=2))
    assert one.estimates is not None and two.estimates is not None
    np.testing.assert_array_equal(one.estimates.points, two.estimates.points)
    np.testing.assert_array_equal(one.estimates.step_needed, two.estimates.step_needed)
    assert to_json(one) == to_json(two)


@functools.cache
def _scenarios() -> dict[str, Any]:
    """The scenarios of scripts/make_sample_bags.py by name: what each bag was made from."""
    return {s.name: s for s in load_script("make_sample_bags").SCENARIOS}


def _swing_entries_ns(name: str) -> list[int]:
    """Stamps of the /gait/targets messages at which the gait entered Swing."""
    entries: list[int] = []
    previous = None
    for m in BagReader(BAGS / name).messages(["/gait/targets"]):
        if m.msg.state == "Swing" and previous != "Swing":
            entries.append(m.stamp_ns)
        previous = m.msg.state
    return entries


@pytest.mark.parametrize("name", WALK_PUSHED)
def test_walking_push_is_found_at_the_swing_entry_with_its_direction(name: str) -> None:
    """Each walking bag's push (scenario: during="swing"): found at the first entry into
    Swing of the recorded gait targets after the scenario's push time, with the scenario's
    duration, impulse and direction, while one foot is in the air (the push lands mid-step)."""
    (push,) = _scenarios()[name].pushes
    assert push.during == "swing"
    analysis = _analyze(name)
    (p,) = analysis.pushes
    assert p.push.start_ns == next(t for t in _swing_entries_ns(name) if t >= push.time * 1e9)
    assert p.push.duration == pytest.approx(push.duration, abs=0.0021)  # one state
    np.testing.assert_allclose(p.push.impulse, np.asarray(push.force) * push.duration, atol=1e-9)
    want = math.degrees(math.atan2(push.force[1], push.force[0]))
    assert abs((p.push.direction_deg - want + 180.0) % 360.0 - 180.0) < 1e-6
    rec = analysis.recording
    assert rec is not None
    i = int(np.searchsorted(rec.stamps_ns, p.push.start_ns))
    assert rec.in_contact[i].sum() == 1  # single support at the push


@pytest.mark.parametrize("name", WALK_SURVIVED)
def test_walking_push_is_survived_and_the_robot_walks_on(name: str) -> None:
    """Survived walking pushes: no fall (the analysis and the gait runner agree), the push
    answered by steps, and the robot still walks at the end like the same walk without a
    push (gait_walk_no_push, same cmd_vel): a foot lifts in the last second and the pelvis
    advances at least half the commanded speed over the last 2 s."""
    analysis = _analyze(name)
    (p,) = analysis.pushes
    assert p.recovered and p.outcome == "stepped" and analysis.fall_ns is None
    assert BagReader(BAGS / name).custom_data["gait_survived"] == "true"
    scenarios = _scenarios()
    assert scenarios[name].cmd_vel == scenarios["gait_walk_no_push"].cmd_vel
    ((_, vx, _),) = scenarios[name].cmd_vel
    for bag in (name, "gait_walk_no_push"):
        rec = _analyze(bag).recording
        assert rec is not None
        stamps, end = rec.stamps_ns, int(rec.stamps_ns[-1])
        lifts = [e for e in foot_events(rec) if e.kind == "liftoff" and e.stamp_ns > end - 1e9]
        assert lifts, bag
        x = rec.base_position[:, 0]
        assert x[-1] - x[np.searchsorted(stamps, end - 2e9)] > 0.5 * vx * 2.0, bag


@pytest.mark.parametrize("name", WALK_PUSHED)
def test_walking_push_flags_and_footholds(name: str) -> None:
    """Per estimator on the walking pushes: first_flag is a raising of the recomputed
    step_needed; a flag already up at the push was raised within 20 ms of the lift-off of
    the foot then in the air (by that walking step's single support, not by the push), all
    others after the push start. The step after the push is the first lift-off after the
    airborne foot has landed; every estimator predicted its foothold within 0.3 m, the SFPE
    within the sole's length."""
    analysis = _analyze(name)
    (p,) = analysis.pushes
    rec = analysis.recording
    assert rec is not None
    events = foot_events(rec)
    i = int(np.searchsorted(rec.stamps_ns, p.push.start_ns))
    airborne = rec.foot_names[int(np.flatnonzero(~rec.in_contact[i])[0])]
    mine = [e for e in events if e.foot == airborne]
    lifted = max(e.stamp_ns for e in mine if e.kind == "liftoff" and e.stamp_ns <= p.push.start_ns)
    landed = min(e.stamp_ns for e in mine if e.kind == "touchdown" and e.stamp_ns > lifted)
    assert p.liftoff is not None and p.liftoff.stamp_ns > landed > p.push.start_ns
    for e, out in enumerate(p.estimators):
        want = _expected_first_flag(analysis, p, e)
        assert want is not None and out.first_flag == pytest.approx(want, abs=1e-9), out.name
        assert out.first_flag is not None
        if out.first_flag < 0.0:
            raised_ns = p.push.start_ns + out.first_flag * 1e9
            assert abs(raised_ns - lifted) <= 20e6, out.name
        assert out.step_error is not None and out.step_error < 0.3, out.name
    sole = np.asarray(
        sole_points_from_mjcf(BAGS.parent / "sim_bridge/models/biped.xml", "left_foot")
    )
    sfpe = p.estimators[ESTIMATORS.index("sfpe")]
    assert sfpe.step_error is not None and sfpe.step_error < np.ptp(sole[:, 0])


def test_walking_push_fall_is_flagged_before_it() -> None:
    """gait_walk_push_left_10Ns_fall: 10 N·s to the left mid-step; the robot steps, then
    falls (the analysis and the gait runner agree) while the same walk without the push
    stays up; every estimator had flagged step_needed more than 0.2 s before the fall."""
    analysis = _analyze("gait_walk_push_left_10Ns_fall")
    (p,) = analysis.pushes
    assert p.outcome == "fell" and not p.recovered and p.liftoff is not None
    assert BagReader(BAGS / "gait_walk_push_left_10Ns_fall").custom_data["gait_survived"] == "false"
    assert _analyze("gait_walk_no_push").fall_ns is None
    assert analysis.fall_ns is not None and analysis.fall_ns > p.liftoff.stamp_ns
    for e in p.estimators:
        assert e.lead_to_fall is not None and e.lead_to_fall > 0.2, e.name


def test_walking_without_a_push() -> None:
    """gait_walk_no_push: the momentum balance finds no push in a walk (foot impacts are not
    pushes), and walking alone raises step_needed: every estimator flags during at least
    half the swing phases (lift-off to touchdown) — so a walking push's first flag alone is
    no proof of a reaction to the push."""
    analysis = _analyze("gait_walk_no_push")
    assert analysis.push_source == "momentum" and analysis.pushes == ()
    assert analysis.fall_ns is None
    rec, batch = analysis.recording, analysis.estimates
    assert rec is not None and batch is not None
    events = foot_events(rec)
    swings = []
    for lift in (e for e in events if e.kind == "liftoff"):
        land = [
            e
            for e in events
            if e.foot == lift.foot and e.kind == "touchdown" and e.stamp_ns > lift.stamp_ns
        ]
        if land:
            swings.append((lift.index, land[0].index))
    assert len(swings) >= 10
    up = batch.step_needed & batch.valid
    for e, name in enumerate(ESTIMATORS):
        flagged = sum(bool(up[a:b, e].any()) for a, b in swings)
        assert flagged >= len(swings) / 2, (name, flagged, len(swings))


def test_odometry_not_above_the_ground_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    """/base_odom with its origin at the start pose (base z from 0): the analysis runs and
    its problems say that the frame is not the one expected."""
    import balance_estimators.bags.analyze as analyze_module

    rec = load_recording(BAGS / "stand_push_forward_small")
    shifted = rec.base_position - [0.0, 0.0, rec.base_position[0, 2]]
    moved = dataclasses.replace(rec, base_position=shifted)
    monkeypatch.setattr(analyze_module, "load_recording", lambda *_a, **_k: moved)
    analysis = analyze_bag(BAGS / "stand_push_forward_small", NO_PLOTS)
    assert any("the base starts at z = 0.000 m" in p for p in analysis.problems)
    assert analysis.fall_ns is None


def test_the_report_says_which_estimator_parameters_it_used(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Without --estimator-config the points are recomputed with the packaged
    config/estimator.yaml (what estimator_node runs); ``defaults`` takes EstimatorConfig();
    the table and the JSON name which, and the two give different SFPE points (measured
    against rigid-body momenta)."""
    from balance_estimators.bags.analyze import LIBRARY_DEFAULTS

    bag = BAGS / "gait_push_forward_11Ns"
    yaml_path = (ROOT / "config" / "estimator.yaml").resolve()
    assert main([str(bag), "-o", str(tmp_path / "a"), "--no-plots"]) == 0
    out = capsys.readouterr().out
    doc = json.loads((tmp_path / "a" / "analysis.json").read_text())
    used = Path(doc["bags"][0]["estimator_config"])  # the installed share's copy or the tree's
    assert f"points recomputed with {used}" in out
    assert used.name == "estimator.yaml" and used.read_text() == yaml_path.read_text()
    argv = [str(bag), "-o", str(tmp_path / "b"), "--no-plots", "--estimator-config", "defaults"]
    assert main(argv) == 0
    assert f"points recomputed with {LIBRARY_DEFAULTS}" in capsys.readouterr().out
    lib = json.loads((tmp_path / "b" / "analysis.json").read_text())
    assert lib["bags"][0]["estimator_config"] == LIBRARY_DEFAULTS

    def sfpe_error(d: dict[str, Any]) -> float:
        (push,) = d["bags"][0]["pushes"]
        return float(push["estimators"]["sfpe"]["step_error_m"])

    assert sfpe_error(doc) != pytest.approx(sfpe_error(lib), abs=1e-4)
    # the same as naming the packaged file
    argv = [str(bag), "-o", str(tmp_path / "c"), "--no-plots", "--estimator-config", str(yaml_path)]
    assert main(argv) == 0
    same = json.loads((tmp_path / "c" / "analysis.json").read_text())
    assert sfpe_error(same) == sfpe_error(doc)


def test_a_humanoid_bag_gets_the_humanoids_soles_from_the_packaged_parameters() -> None:
    """The packaged config/estimator.yaml (the analysis default) holds the biped's sole
    corners; for a bag of another model the suite takes that model's own soles (they were
    the biped's 0.18 m x 0.10 m box at z = -0.05 for a humanoid bag)."""
    from balance_estimators.bags.analyze import _make_estimator, resolve_estimator_config
    from balance_estimators.robot import load_robot
    from balance_estimators.suite import BalanceEstimator, EstimatorConfig

    config, note = resolve_estimator_config(None)
    assert config is not None and note is None
    path = str(ROOT / "sim_bridge" / "models" / "humanoid.xml")
    got = _make_estimator(path, config)
    want = BalanceEstimator(load_robot(path), EstimatorConfig())
    np.testing.assert_array_equal(got._sole_l, want._sole_l)
    np.testing.assert_array_equal(got._sole_r, want._sole_r)
    biped = str(ROOT / "sim_bridge" / "models" / "biped.xml")
    assert got.config.angular_momentum == _make_estimator(biped, config).config.angular_momentum


def test_without_a_packaged_parameter_file_the_analysis_says_it_used_the_defaults(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A package installed without its config/ (no ament share, no source tree): the
    analysis runs with the library defaults and its problems say so (it failed every bag)."""
    import balance_estimators.nodes.common as common
    from balance_estimators.bags.analyze import LIBRARY_DEFAULTS
    from balance_estimators.errors import ConfigError

    def missing(filename: str) -> Path:
        raise ConfigError(f'parameter file "{filename}" not found in the package share')

    monkeypatch.setattr(common, "config_path", missing)
    analysis = analyze_bag(BAGS / "stand_push_forward_small", NO_PLOTS)
    assert analysis.estimator_config == LIBRARY_DEFAULTS
    assert any("not found" in p and "library defaults" in p for p in analysis.problems)
