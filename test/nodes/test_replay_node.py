"""bag_replay over real DDS: order, timing, /clock, filter/remap, loop, and estimator replay.

The replay node runs as a separate process (``wait_for_subscribers:=true`` so nothing is
sent before discovery matched this test's readers); this process subscribes raw and keeps
the middleware's reception time of every message.

Timing: see :func:`test_every_message_in_order_with_original_timing` for what is asserted
and why it does not depend on how busy the machine is.
"""

from __future__ import annotations

import random
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from balance_msgs.msg import BalanceEstimate  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros_util import fill, peer_process, wait_for  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from balance_estimators.bags.reader import BagReader  # noqa: E402
from balance_estimators.bags.recorder import TOPIC_TYPES, BagRecorder  # noqa: E402

pytestmark = pytest.mark.dds
ROOT = Path(__file__).resolve().parents[2]
REPLAY = ROOT / "balance_estimators" / "nodes" / "replay_node.py"
ESTIMATOR = ROOT / "balance_estimators" / "nodes" / "estimator_node.py"
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
T0_NS = 3_000_000_000
PERIOD_NS = 5_000_000  # 200 Hz
N = 400  # 2 s
CLASSES = {
    "/joint_states": JointState,
    "/base_odom": Odometry,
    "/balance/estimate": BalanceEstimate,
}


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2 s of /joint_states and /base_odom at 200 Hz and /balance/estimate at 10 Hz (no /clock)."""
    from rclpy.serialization import serialize_message

    path = tmp_path_factory.mktemp("replay") / "synthetic"
    with BagRecorder(path) as rec:
        for i in range(N):
            stamp = T0_NS + i * PERIOD_NS
            js = JointState(name=["a", "b"], position=[0.1 * i, -1.0], velocity=[1.0, float(i)])
            js.header.stamp.sec, js.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
            odom = Odometry(child_frame_id="pelvis")
            odom.header.stamp = js.header.stamp
            odom.pose.pose.position.x = 0.001 * i
            rec.write("/joint_states", TOPIC_TYPES["/joint_states"], stamp, js)
            rec.write("/base_odom", TOPIC_TYPES["/base_odom"], stamp, odom)
            if i % 20 == 10:
                est = fill(BalanceEstimate(), random.Random(i))
                rec.write_raw(
                    "/balance/estimate", TOPIC_TYPES["/balance/estimate"], stamp,
                    serialize_message(est),
                )  # fmt: skip
    return path


@pytest.fixture(scope="module")
def ros() -> Any:
    """This process's node and a spin function."""
    rclpy.init()
    node = rclpy.create_node("test_replay_node")
    yield node, lambda: rclpy.spin_once(node, timeout_sec=0.02)
    node.destroy_node()
    rclpy.shutdown()


class Inbox:
    """Raw subscriptions that keep (topic, reception time ns, bytes) in arrival order."""

    def __init__(self, node: Any, topics: dict[str, Any]) -> None:
        self.items: list[tuple[str, int, bytes]] = []
        self._node = node
        self._subs = [
            node.create_subscription(cls, topic, self._callback(topic), QOS, raw=True)
            for topic, cls in topics.items()
        ]

    def _callback(self, topic: str) -> Any:
        def on_message(raw: bytes, info: dict[str, Any]) -> None:
            self.items.append((topic, int(info["received_timestamp"]), raw))

        return on_message

    def of(self, topic: str) -> list[tuple[int, bytes]]:
        """(reception time, bytes) of one topic."""
        return [(t, raw) for top, t, raw in self.items if top == topic]

    def close(self) -> None:
        """Destroy the subscriptions."""
        for sub in self._subs:
            self._node.destroy_subscription(sub)


def _replay(bag: Path, *params: str) -> list[str]:
    args = ["--ros-args", "-p", f"bag:={bag}", "-p", "wait_for_subscribers:=true"]
    for p in params:
        args += ["-r", p] if p.startswith("/") else ["-p", p]
    return args


def _play_to_end(spin: Any, proc: subprocess.Popen[str], timeout: float = 30.0) -> str:
    """Spin until the replay process exits by itself; return its output."""
    assert wait_for(lambda: proc.poll() is not None, spin, timeout), "replay did not finish"
    for _ in range(10):  # the last acknowledged messages may still wait in our reader
        spin()
    assert proc.stdout is not None
    out = proc.stdout.read()
    assert proc.returncode == 0, out
    return out


def _bag_items(bag: Path, topics: set[str]) -> list[tuple[str, int, bytes]]:
    items = [(m.topic, m.stamp_ns, m.msg) for m in BagReader(bag).messages(raw=True)]
    return sorted((i for i in items if i[0] in topics), key=lambda i: i[1])


CLOCK_PERIOD_S = 0.01  # the replay's generated /clock (clock_rate 100 Hz), bag time


def _pace(t_bag: np.ndarray, t_recv: np.ndarray) -> float:
    """Repeated-median (Siegel) slope of reception time over bag time (s/s): for each message
    the median slope to every message at least a quarter of the bag away, then the median of
    those. A stretch of messages held up and then delivered in one burst, up to a quarter of
    the bag long and anywhere in it, moves it by 0.1 % (simulated). A Theil–Sen median over
    pairs half the bag apart, used before, is mostly pairs with an early message: a burst
    of the first fifth of the bag moved it 9 %, of the first quarter 18 % (the one CI
    failure read 17 %)."""
    apart = t_bag[None, :] - t_bag[:, None]
    far = np.abs(apart) >= t_bag[-1] / 4
    slopes = (t_recv[None, :] - t_recv[:, None]) / np.where(far, apart, 1.0)
    return float(np.median(np.nanmedian(np.where(far, slopes, np.nan), axis=1)))


@pytest.mark.parametrize("rate", [1.0, 2.0])
def test_every_message_in_order_with_original_timing(ros: Any, bag: Path, rate: float) -> None:
    """All 820 messages arrive byte-identical and in stamp order; they are paced by the
    bag: reception time over bag time has slope 1/rate within 5 %, and the typical message
    (median) is within one /clock period (10 ms of bag time = 10 ms / rate) of its place in
    that schedule; /clock (generated, 100 Hz) runs from the first stamp through the last,
    never backwards.

    Why these bounds, and why they hold on a loaded machine: the node sleeps until each
    message's due time (absolute, on one monotonic clock) and publishes from Python. Load
    only makes a message late (a woken thread may wait a scheduler slice, several ms, for a
    CPU; the old bounds on the 95th percentile and the worst case measured exactly that),
    and a late message does not delay the later ones. So the test asserts what a replay
    controls, with statistics that a minority of late messages cannot move:

    - the pace, a repeated median of pairwise slopes (:func:`_pace`): independent delays
      cancel in it; 5 % is 50 ms of drift at rate 2, 100 ms at rate 1,
      while a rate factor applied wrongly (1 ↔ 2) is 100 % off and publishing as fast as
      possible is ~100 % off;
    - the median deviation from the schedule (after removing the constant delivery latency,
      the median lag), bounded by one generated /clock period at that rate: a sim-time
      subscriber sees the typical message within the clock tick it was recorded at. More
      than half the messages late by a whole clock tick would be a replay that bunches
      (e.g. one burst per executor tick, or a schedule restarted per topic), not jitter:
      quiet 0.2–1 ms, at load ≈ 6 once 2.1 ms (bound 10 ms at rate 1, 5 ms at rate 2).

    No bound on the worst message: its lateness is how busy the machine is, not a property
    of the replay.

    ``delay:=0.5`` (counted from the subscriber match) lets this test's readers finish their
    side of discovery before the first message. Once, on a loaded CI machine, the 1 s bag
    used before arrived paced at rate 1.17 under the old statistic (what a burst of its first
    quarter second does to it; not reproduced in 20 runs at full CPU load since); the node's
    own line (how late its latest publish was) goes with every failure here, to tell a late
    publisher from a late delivery."""
    node, spin = ros
    inbox = Inbox(node, {**CLASSES, "/clock": Clock})
    try:
        with peer_process(REPLAY, *_replay(bag, f"rate:={rate}", "delay:=0.5"), ready=" up") as p:
            out = _play_to_end(spin, p)
        want = _bag_items(bag, set(CLASSES))
        for topic in CLASSES:  # every message, unchanged, in order on its topic
            assert [raw for _, raw in inbox.of(topic)] == [r for t, _, r in want if t == topic]
        # Across topics (separate readers): reception times follow the bag stamps.
        stamp_of = {(t, raw): s for t, s, raw in want}
        got = sorted((t_recv, stamp_of[(t, raw)]) for t, t_recv, raw in inbox.items if t in CLASSES)
        assert all(np.diff([s for _, s in got]) >= 0), f"messages left in stamp order\n{out}"
        t_recv = (np.array([t for t, _ in got]) - got[0][0]) * 1e-9
        t_bag = (np.array([s for _, s in got]) - got[0][1]) * 1e-9
        pace = _pace(t_bag, t_recv)
        lag = t_recv - t_bag / rate
        deviation = np.abs(lag - np.median(lag))  # a constant latency is no timing error
        worst = f"worst deviations (s) {np.sort(deviation)[-10:]}\n{out}"
        assert abs(pace * rate - 1.0) <= 0.05, (
            f"paced at rate {1 / pace:.3f}, asked {rate}; {worst}"
        )
        assert np.median(deviation) <= CLOCK_PERIOD_S / rate, worst
        from rclpy.serialization import deserialize_message

        clock = [deserialize_message(raw, Clock).clock for _, raw in inbox.of("/clock")]
        ns = np.array([c.sec * 1_000_000_000 + c.nanosec for c in clock])
        assert ns[0] == T0_NS and ns[-1] >= T0_NS + (N - 1) * PERIOD_NS - 10_000_000
        assert np.all(np.diff(ns) > 0) and len(ns) == N // 2  # 100 Hz of a 200 Hz bag
    finally:
        inbox.close()


def test_topic_filter_start_offset_and_remap(ros: Any, bag: Path) -> None:
    """topics:=[/joint_states], start_offset:=1.0, clock:=never and the ROS remap
    /joint_states:=/replayed/joint_states: exactly the joint states stamped from 1 s on
    arrive, on /replayed/joint_states only; no /base_odom, no /clock."""
    node, spin = ros
    inbox = Inbox(
        node,
        {
            "/replayed/joint_states": JointState,
            "/joint_states": JointState,
            "/base_odom": Odometry,
            "/clock": Clock,
        },
    )
    params = (
        "topics:=[/joint_states]",
        "start_offset:=1.0",
        "clock:=never",
        "rate:=4.0",
        "/joint_states:=/replayed/joint_states",
    )
    try:
        with peer_process(REPLAY, *_replay(bag, *params), ready=" up") as proc:
            _play_to_end(spin, proc)
        want = [raw for _, s, raw in _bag_items(bag, {"/joint_states"}) if s >= T0_NS + 10**9]
        assert len(want) == N // 2
        assert [raw for _, raw in inbox.of("/replayed/joint_states")] == want
        assert {t for t, _, _ in inbox.items} == {"/replayed/joint_states"}
    finally:
        inbox.close()


def test_delay_counts_from_the_subscriber_match(ros: Any, bag: Path) -> None:
    """wait_for_subscribers:=true with delay:=1.0, and this test subscribes only 1.5 s after
    the replay is up: nothing arrives within 1 s of subscribing (a delay counted from the
    start would have passed already), and then the whole bag does."""
    node, spin = ros
    with peer_process(
        REPLAY, *_replay(bag, "delay:=1.0", "rate:=8.0", "topics:=[/joint_states]"), ready=" up"
    ) as proc:
        wait_for(lambda: False, spin, 1.5)
        inbox = Inbox(node, {"/joint_states": JointState})
        try:
            assert not wait_for(lambda: bool(inbox.items), spin, 0.95), "played before the delay"
            _play_to_end(spin, proc)
            assert len(inbox.of("/joint_states")) == N
        finally:
            inbox.close()


def test_loop_plays_again_until_ctrl_c(ros: Any, bag: Path) -> None:
    """loop:=true at rate 10 (0.1 s per pass) replays the bag again and again: more than two
    passes of joint states arrive, each pass in order; Ctrl-C ends the node with exit code 0."""
    node, spin = ros
    inbox = Inbox(node, {"/joint_states": JointState})
    try:
        with peer_process(
            REPLAY, *_replay(bag, "loop:=true", "rate:=10.0", "topics:=[/joint_states]"),
            ready=" up",
        ) as proc:  # fmt: skip
            assert wait_for(lambda: len(inbox.items) > 2 * N + 10, spin, 20)
            assert proc.poll() is None, "a looping replay keeps running"
            proc.send_signal(2)
            assert proc.wait(10) == 0
        want = [raw for _, _, raw in _bag_items(bag, {"/joint_states"})]
        got = [raw for _, _, raw in inbox.items]
        assert got[: 2 * N] == want + want
    finally:
        inbox.close()


def test_a_loop_with_nothing_to_play_ends_instead_of_spinning(ros: Any, bag: Path) -> None:
    """loop:=true with start_offset past the end of the bag: one empty pass, a warning that
    says why, then the end of the bag as without loop (exit 0), not endless empty passes."""
    node, spin = ros
    inbox = Inbox(node, {"/joint_states": JointState})
    try:
        params = ("loop:=true", "start_offset:=1000.0", "topics:=[/joint_states]")
        with peer_process(REPLAY, *_replay(bag, *params), ready=" up") as proc:
            out = _play_to_end(spin, proc)
        assert out.count("played 0 messages") == 1, out
        assert "nothing to replay (start_offset past the end of the bag" in out
        assert inbox.items == []
    finally:
        inbox.close()


def test_missing_bag_is_a_configuration_error(tmp_path: Path) -> None:
    """bag:=<a path that is no bag> ends the node at once with exit code 2 and one line that
    names the bag, not a traceback."""
    res = subprocess.run(
        [sys.executable, str(REPLAY), *_replay(tmp_path / "nothing_here")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode == 2, res.stdout + res.stderr
    assert "nothing_here" in res.stderr and "Traceback" not in res.stdout + res.stderr


# -- the key test: estimator_node fed from a bag reproduces the recorded estimates --


@pytest.fixture(scope="module")
def sim_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """0.4 s of the biped after a push, recorded in-process at 500 Hz with the library's
    estimate of every state (SimBagRecorder, config/estimator.yaml)."""
    from balance_estimators.bags.simrecord import SimBagRecorder
    from balance_estimators.suite import estimator_from_yaml
    from sim_bridge import Simulation

    path = tmp_path_factory.mktemp("estimator") / "pushed"
    sim = Simulation("biped", keyframe="standing")
    sim.hold()
    sim.apply_push("pelvis", force_world=[120.0, 40.0, 0.0], duration=0.1)
    estimator = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    with SimBagRecorder(path, sim, estimator, estimate_every=1, markers_every=0) as rec:
        sim.run(0.4, callback=rec, every=2)
    return path


def _points(msg: Any) -> dict[str, tuple[float, float, float, bool, bool, int]]:
    from balance_estimators.suite import ESTIMATORS

    out = {}
    for name in ESTIMATORS:
        p = getattr(msg, name)
        out[name] = (p.point.x, p.point.y, p.point.z, p.valid, p.step_needed, p.status)
    return out


SAMPLE_BAG = ROOT / "bags" / "stand_push_forward_small"


@pytest.mark.parametrize("which", ["recorded_here", "sample_bag"])
def test_estimator_node_fed_from_bag_reproduces_recorded_estimates(
    ros: Any, sim_bag: Path, which: str
) -> None:
    """estimator_node (own process) fed /joint_states, /base_odom and /foot_contacts by the
    replay node publishes one estimate per replayed state, and each one whose stamp has an
    estimate in the bag equals it: every point to 1e-9 m, same valid/step_needed/status,
    SFPE energy to 1e-9. Bags (replayed at rate 0.5): recorded here in-process (200 states,
    an estimate of each) and the sample bag bags/stand_push_forward_small (made by
    scripts/make_sample_bags.py; from 0.4 s, before its push: 1300 states at 500 Hz, 260
    estimates at 100 Hz)."""
    bag, offset = (sim_bag, 0.0) if which == "recorded_here" else (SAMPLE_BAG, 0.4)
    js = [m.stamp_ns for m in BagReader(bag).messages(["/joint_states"], raw=True)]
    states = sum(s >= js[0] + offset * 1e9 for s in js)
    from rclpy.serialization import deserialize_message

    node, spin = ros
    recorded = {m.stamp_ns: m.msg for m in BagReader(bag).messages(["/balance/estimate"], raw=True)}
    recorded = {s: m for s, m in recorded.items() if s >= js[0] + offset * 1e9}
    assert len(recorded) == (200 if which == "recorded_here" else 260)
    inbox = Inbox(node, {"/balance/estimate": BalanceEstimate})
    params = ("topics:=[/joint_states,/base_odom,/foot_contacts]", "clock:=never", "rate:=0.5")
    params += (f"start_offset:={offset}",)
    try:
        # the sample bag's estimates come from the library's default EstimatorConfig
        # (scripts/make_sample_bags.py), whose SFPE momentum is "thesis"; estimator.yaml's is
        # "measured" since the thesis form diverges near the anchor's vertical
        node_args = () if which == "recorded_here" else ("-p", "sfpe.angular_momentum:=thesis")
        with peer_process(ESTIMATOR, "--ros-args", *node_args, ready=" up", timeout=60):
            # The replay waits for the estimator's subscriptions, not for this reader to have
            # matched the estimator's publisher: without this wait a slow discovery lost the
            # first estimates (once only 39 of 200 arrived, in a fresh-clone CI run).
            assert wait_for(lambda: node.count_publishers("/balance/estimate") > 0, spin, 30)
            with peer_process(REPLAY, *_replay(bag, *params), ready=" up") as proc:
                _play_to_end(spin, proc)
                # 5.2 s of bag at rate 0.5; the wait is generous because a loaded 2-core
                # machine delays the estimator (1206 of 1300 had arrived after 10 s once)
                assert wait_for(lambda: len(inbox.items) >= states, spin, 30), len(inbox.items)
            time.sleep(0.2)
            spin()
        got = [deserialize_message(raw, BalanceEstimate) for _, _, raw in inbox.items]
        assert len(got) == states
        stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in got]
        assert set(recorded) <= set(stamps)
        steps = 0
        for msg, stamp in zip(got, stamps, strict=True):
            if stamp not in recorded:
                continue
            ref = deserialize_message(recorded[stamp], BalanceEstimate)
            for name, (x, y, z, valid, step, status) in _points(msg).items():
                rx, ry, rz, rvalid, rstep, rstatus = _points(ref)[name]
                assert np.allclose([x, y, z], [rx, ry, rz], atol=1e-9, rtol=0), (name, stamp)
                assert (valid, step, status) == (rvalid, rstep, rstatus), (name, stamp)
                steps += step
            assert abs(msg.sfpe_energy - ref.sfpe_energy) <= 1e-9
        assert steps > 0, "the push makes at least one estimator ask for a step"
    finally:
        inbox.close()
