"""estimator_node fed at 1 kHz from another process: drops, input-stamp → estimate latency, and
the node's CPU cost per message, each with a floor measured in the same run.

A pushed-biped trajectory (2 s of the in-process MuJoCo simulation) is serialized once; this
process replays it cyclically as /joint_states, /base_odom and /foot_contacts at 1 kHz
(pre-serialized CDR bytes with the stamp patched in: wall clock at publication), with the node
running as its own process. This process also subscribes to /balance/estimate (raw bytes,
only the stamp read) and measures, per estimate, receive time − input stamp (which includes
the DDS hop there and back). The feeder is kept light on purpose: at ≈ 0.6 ms per tick of
message building it was itself the bottleneck and its own receive queue showed as latency.

Figures:

* stream: inputs published, estimates received (drops), latency median / p90 / p99 /
  p99.9 / max and the range of the p99 over the stream's whole 10 s windows (by input stamp),
  achieved input and output rates, the node process's CPU time per message (all threads,
  from /proc: load-independent-ish, unlike the latency);
* in-process per-tick cost: the node object built in this process, its three raw callbacks
  called directly with the same bytes (decode → state → estimate → encode → publish), median
  µs per tick (the executor's dispatch is not included: it is the difference to the
  process CPU figure above);
* floors: the library's ``BalanceEstimator.estimate`` on the same states, and
  ``rclpy.serialization.deserialize_message`` of the three inputs (what a non-raw
  subscription pays before the first line of a callback).

    .venv/bin/python benchmarks/bench_estimator_node.py [--seconds 60] [--quick] [--markers]
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import statistics
import struct
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
for _p in (ROOT, ROOT / "benchmarks"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))
_common = importlib.import_module("_common")  # benchmarks/_common.py (see its docstring)

_STAMP = struct.Struct("<iI")  # header.stamp right after the 4-byte CDR encapsulation
WINDOW_S = 10.0  # latency p99 per window of the stream (input stamps), s


def _cpu_seconds(pid: int) -> float:
    """utime + stime of process ``pid`` (all threads), s."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _stamped(template: bytes, ns: int) -> bytes:
    buf = bytearray(template)
    _STAMP.pack_into(buf, 4, *divmod(ns, 1_000_000_000))
    return bytes(buf)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds",
        type=_common.positive_float,
        default=60.0,
        help="duration of the 1 kHz stream",
    )
    parser.add_argument(
        "--rate", type=_common.positive_float, default=1000.0, help="input rate, Hz"
    )
    parser.add_argument("--quick", action="store_true", help="5 s instead of 60 s")
    parser.add_argument(
        "--markers",
        action="store_true",
        help="node publishes MarkerArray (every 50th estimate) and this process subscribes",
    )
    parser.add_argument(
        "--nice",
        type=int,
        default=0,
        help="niceness of the node and of this feeder (negative: needs privileges; a real-time "
        "deployment would give the estimator priority over batch jobs)",
    )
    parser.add_argument("--dump", type=Path, help="save (receive ns, stamp ns) rows as .npy")
    args = parser.parse_args()
    seconds = 5.0 if args.quick else args.seconds
    domain = _common.ros_domain()  # before rclpy: the node process inherits it
    node_args = ["--ros-args", "-p", f"publish.markers:={'true' if args.markers else 'false'}"]

    import numpy as np
    import rclpy
    from balance_msgs.msg import BalanceEstimate, FootContacts
    from nav_msgs.msg import Odometry
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray

    from balance_estimators.bags.convert import foot_contacts_msg, joint_state_msg, odometry_msg
    from balance_estimators.nodes import estimator_node
    from balance_estimators.nodes.rosmsg import to_ros
    from balance_estimators.robot import mujoco_to_pinocchio
    from balance_estimators.suite import estimator_from_yaml
    from sim_bridge import Simulation

    # A pushed biped, 2 s at 1 kHz, reused cyclically.
    sim = Simulation("biped", keyframe="standing")
    sim.hold()
    sim.apply_push("pelvis", force_world=[100.0, 30.0, 0.0], duration=0.1)
    states, truth = [], []
    for _ in range(2000):
        sim.step(1)
        states.append(sim.state())
        truth.append((sim.data.qpos.copy(), sim.data.qvel.copy()))
    # (odometry, contacts, joint state) CDR bytes per state, stamped 0 (patched when sent)
    inputs = [
        (
            serialize_message(to_ros(Odometry, odometry_msg(s.base, 0))),
            serialize_message(to_ros(FootContacts, foot_contacts_msg(s.contacts, 0))),
            serialize_message(to_ros(JointState, joint_state_msg(s.joints, 0))),
        )
        for s in states
    ]

    # Floors: the library call and rclpy's deserialization of the three inputs.
    est = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    est.warm_up()
    lib = []
    for (qpos, qvel), s in zip(truth, states, strict=True):
        rs = mujoco_to_pinocchio(est.robot, qpos, qvel)
        t0 = time.perf_counter()
        est.estimate(rs.q, rs.v, s.contacts.in_contact, s.contacts.cop)
        lib.append(time.perf_counter() - t0)
    deser = []
    for o, c, j in inputs:
        t0 = time.perf_counter()
        deserialize_message(o, Odometry)
        deserialize_message(c, FootContacts)
        deserialize_message(j, JointState)
        deser.append(time.perf_counter() - t0)

    # In-process: the node's three raw callbacks per tick, called directly.
    rclpy.init(args=["bench", *node_args])
    local = estimator_node.make_node()
    ticks: list[float] = []
    for rep in range(2):  # the first pass warms caches, the second is measured
        ticks.clear()
        for i, (o, c, j) in enumerate(inputs):
            ns = (rep + 1) * 10_000_000_000 + i * 1_000_000
            o, c, j = _stamped(o, ns), _stamped(c, ns), _stamped(j, ns)
            t0 = time.perf_counter()
            local.on_odom(o)
            local.on_contacts(c)
            local.on_joint_states(j)
            ticks.append(time.perf_counter() - t0)
    in_process_ok = local.diag.counts["ok_estimates"]
    local.destroy_node()
    rclpy.shutdown()

    node = subprocess.Popen(
        [sys.executable, str(ROOT / "balance_estimators/nodes/estimator_node.py"), *node_args],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    node_out = _common.Drain(node)  # read to the end: a chatty node never blocks on the pipe
    node_out.wait_for(" up", 60)
    if args.nice:  # every thread of both processes (Linux niceness is per thread)
        for pid in (node.pid, os.getpid()):
            for task in Path(f"/proc/{pid}/task").iterdir():
                os.setpriority(os.PRIO_PROCESS, int(task.name), args.nice)
    rclpy.init()
    n = rclpy.create_node("bench_estimator_node")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pj = n.create_publisher(JointState, "/joint_states", qos)
    po = n.create_publisher(Odometry, "/base_odom", qos)
    pf = n.create_publisher(FootContacts, "/foot_contacts", qos)
    received: list[tuple[int, int]] = []  # (receive ns, input stamp ns)

    def on_estimate(raw: bytes) -> None:
        sec, nsec = _STAMP.unpack_from(raw, 4)
        received.append((time.time_ns(), sec * 1_000_000_000 + nsec))

    n.create_subscription(BalanceEstimate, "/balance/estimate", on_estimate, qos, raw=True)
    markers: list[int] = []
    if args.markers:  # the node builds markers only for a subscriber: be one

        def on_markers(raw: bytes) -> None:
            markers.append(len(raw))

        n.create_subscription(MarkerArray, "/balance/markers", on_markers, 10, raw=True)
    executor = EventsExecutor()  # spun once at a time (see estimator_node.EventsSpinner)
    executor.add_node(n)
    deadline = time.monotonic() + 20
    while (
        min(p.get_subscription_count() for p in (pj, po, pf)) == 0 or n.count_publishers(
            "/balance/estimate") == 0
    ) and time.monotonic() < deadline:  # fmt: skip
        executor.spin_once(timeout_sec=0.05)
    time.sleep(0.5)  # discovery of the reverse direction

    gc.collect()
    gc.freeze()  # as the node does: no full collection of this process's heap mid-stream
    period = 1.0 / args.rate
    total = int(seconds * args.rate)
    pub_cost = []
    cpu0 = _cpu_seconds(node.pid)
    t_start = t_next = time.monotonic()
    first_stamp = time.time_ns()
    for i in range(total):
        o, c, j = inputs[i % len(inputs)]
        stamp = time.time_ns()
        t0 = time.perf_counter()
        po.publish(_stamped(o, stamp))
        pf.publish(_stamped(c, stamp))
        pj.publish(_stamped(j, stamp))
        pub_cost.append(time.perf_counter() - t0)
        t_next += period
        while (left := t_next - time.monotonic()) > 0:
            executor.spin_once(timeout_sec=left)
    t_sent = time.monotonic()
    end = t_sent + 5.0
    while len(received) < total and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    cpu = _cpu_seconds(node.pid) - cpu0
    lat = np.array([r - s for r, s in received]) * 1e-6
    rx = np.array([r for r, _ in received]) * 1e-9
    print(
        f"estimator_node at {args.rate:.0f} Hz for {seconds:.0f} s (biped, markers "
        f"{'on' if args.markers else 'off'}, nice {args.nice}, ROS domain {domain}), machine: "
        f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the end"
    )
    print(
        f"  inputs published       {total} in {t_sent - t_start:.2f} s "
        f"({total / (t_sent - t_start):.0f} Hz)"
    )
    print(f"  estimates received     {len(received)}  (dropped {total - len(received)})")
    if args.markers:
        print(f"  marker arrays received {len(markers)}")
    if len(lat):
        late = lat > 2.0
        windows = len(np.unique(((rx[late] - rx[0]) / 0.1).astype(int))) if late.any() else 0
        print(
            f"  estimates later than 2 ms  {int(late.sum())} "
            f"(in {windows} of {int((rx[-1] - rx[0]) / 0.1) + 1} 100-ms windows)"
        )
    if args.dump:
        np.save(args.dump, np.array(received, dtype=np.int64))
    if len(lat) > 1:
        p50, p90, p99, p999 = np.percentile(lat, [50, 90, 99, 99.9])
        print(
            f"  latency stamp→estimate median {p50:.3f} ms, p90 {p90:.3f} ms, "
            f"p99 {p99:.3f} ms, p99.9 {p999:.3f} ms, max {lat.max():.3f} ms"
        )
        # per whole window of the stream, by input stamp (the last partial window left out)
        st = (np.array([s for _, s in received]) - first_stamp) * 1e-9
        nwin = int((t_sent - t_start) // WINDOW_S)
        win = (st // WINDOW_S).astype(int)
        p99s = [np.percentile(lat[win == k], 99) for k in range(nwin) if (win == k).sum() > 1]
        if p99s:
            print(
                f"  latency p99 per {WINDOW_S:g} s window  {min(p99s):.3f}–{max(p99s):.3f} ms "
                f"({len(p99s)} window{'s' if len(p99s) > 1 else ''})"
            )
        else:
            print(f"  latency p99 per {WINDOW_S:g} s window  n/a (stream < {WINDOW_S:g} s)")
        print(f"  estimate rate          {(len(rx) - 1) / (rx[-1] - rx[0]):.0f} Hz")
    print(f"  node process CPU       {cpu / total * 1e6:.0f} us per input tick (all threads)")
    print(
        f"  in-process node tick   median {statistics.median(ticks) * 1e6:.1f} us "
        f"(3 raw callbacks: decode, state, estimate, encode, publish; {in_process_ok} estimates)"
    )
    print(
        f"  floor: library estimate median {statistics.median(lib) * 1e6:.1f} us; "
        f"deserialize_message of the 3 inputs median {statistics.median(deser) * 1e6:.1f} us; "
        f"feeder publish of the 3 inputs median {statistics.median(pub_cost) * 1e6:.1f} us"
    )
    n.destroy_node()
    rclpy.shutdown()
    node.send_signal(2)
    try:
        node.wait(timeout=20)
    except subprocess.TimeoutExpired:
        print("  (the node did not exit on SIGINT within 20 s: killed)")
        node.kill()
    return 0 if len(received) == total else 1


if __name__ == "__main__":
    sys.exit(main())
