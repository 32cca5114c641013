"""Recording a 1 kHz live stream with the ``bag_recorder`` node: zero dropped messages?

* stream: another process publishes /joint_states, /base_odom, /foot_contacts and
  /balance/estimate at 1 kHz each (4000 messages/s; biped-sized messages from a simulation
  state and the suite's estimate; reliable, keep-last 1000), on an absolute 1 ms schedule,
  after the recorder has subscribed every topic;
* recorder: ``bag_recorder`` started as a subprocess with its default parameters (all the
  project topics, reliable adapted QoS, queue depth 1000) and a temporary ``output_dir``.
  Once its /diagnostics count every message (or 15 s after the publisher ends), Ctrl-C
  closes the bag, which is then read back: per topic, published vs recorded vs dropped, and
  whether the recorded header stamps are exactly the published sequence;
* floor: the same messages written in-process with ``BagRecorder.write`` (serialization +
  MCAP + zstd), median µs per message over trials, next to the recorder process's CPU time
  per recorded message (rclpy take + queue + ``write_raw``).

The machine is shared, so the load average is printed. Usage:
``python benchmarks/bench_record.py [--quick]`` (60 s stream; ``--quick``: 5 s).
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, ROOT / "benchmarks"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))
_common = importlib.import_module("_common")  # benchmarks/_common.py (see its docstring)

__all__ = ["main"]

RATE_HZ = 1000
TOPICS = ("/joint_states", "/base_odom", "/foot_contacts", "/balance/estimate")


def _payloads() -> dict[str, dict[str, Any]]:
    """One message per topic as the bags' plain dicts: a pushed biped and its estimate."""
    from balance_estimators.bags.convert import (
        balance_estimate_msg,
        foot_contacts_msg,
        joint_state_msg,
        odometry_msg,
    )
    from balance_estimators.robot import mujoco_to_pinocchio
    from balance_estimators.suite import estimator_from_yaml
    from sim_bridge.sim import Simulation

    sim = Simulation("biped", keyframe="standing")
    sim.hold()
    sim.apply_push("pelvis", force_world=[120.0, 40.0, 0.0], duration=0.1)
    sim.step(50)
    state = sim.state()
    est = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    rs = mujoco_to_pinocchio(est.robot, sim.data.qpos, sim.data.qvel)
    c = state.contacts
    result = est.estimate(rs.q, rs.v, contacts=c.in_contact, cop=c.cop if c.any_contact else None)
    return {
        "/joint_states": joint_state_msg(state.joints, 0),
        "/base_odom": odometry_msg(state.base, 0),
        "/foot_contacts": foot_contacts_msg(state.contacts, 0),
        "/balance/estimate": balance_estimate_msg(result, 0),
    }


def _stamp(i: int) -> tuple[int, int]:
    """Header stamp of the ``i``-th tick: 1 s + i ms (sec, nanosec)."""
    return divmod(1_000_000_000 + i * 1_000_000, 1_000_000_000)


def publisher(duration: float) -> None:
    """Child process: publish every topic at 1 kHz for ``duration`` s once subscribed."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from balance_estimators.bags.recorder import TOPIC_TYPES
    from balance_estimators.nodes.recorder_node import message_class
    from balance_estimators.nodes.rosmsg import to_ros

    msgs = {t: to_ros(message_class(TOPIC_TYPES[t]), m) for t, m in _payloads().items()}
    rclpy.init()
    node = rclpy.create_node("bench_record_publisher")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pubs = {t: node.create_publisher(type(msgs[t]), t, qos) for t in TOPICS}
    while any(p.get_subscription_count() == 0 for p in pubs.values()):
        time.sleep(0.01)
    time.sleep(0.3)
    n = round(duration * RATE_HZ)
    sent = dict.fromkeys(TOPICS, 0)
    late = 0
    start = time.monotonic()
    for i in range(n):
        wait = start + i / RATE_HZ - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        elif wait < -0.005:
            late += 1
        sec, nanosec = _stamp(i)
        for t in TOPICS:
            m = msgs[t]
            m.header.stamp.sec, m.header.stamp.nanosec = sec, nanosec
            pubs[t].publish(m)
            sent[t] += 1
    elapsed = time.monotonic() - start
    acked = all(p.wait_for_all_acked(rclpy.duration.Duration(seconds=30)) for p in pubs.values())
    print(
        "RESULT " + json.dumps({"sent": sent, "elapsed": elapsed, "late": late, "acked": acked}),
        flush=True,
    )
    try:
        while True:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    node.destroy_node()
    rclpy.try_shutdown()


def floor(n: int, trials: int) -> dict[str, float]:
    """Median µs per message, in-process, of ``BagRecorder.write`` of the stream's messages
    (serialization included) and of ``write_raw`` of their CDR bytes (what the node does)."""
    from balance_estimators.bags.messages import build_message
    from balance_estimators.bags.recorder import TOPIC_TYPES, BagRecorder
    from balance_estimators.bags.typestore import balance_typestore

    payloads = _payloads()
    store = balance_typestore()
    cdr = {
        t: bytes(store.serialize_cdr(build_message(TOPIC_TYPES[t], m, store), TOPIC_TYPES[t]))
        for t, m in payloads.items()
    }
    out: dict[str, list[float]] = {"write": [], "write_raw": []}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(trials):
            for how in out:
                t0 = time.perf_counter()
                with BagRecorder(Path(tmp) / f"{how}{k}") as rec:
                    for i in range(n):
                        stamp = 1_000_000_000 + i * 1_000_000
                        for t in TOPICS:
                            if how == "write":
                                rec.write(t, TOPIC_TYPES[t], stamp, payloads[t])
                            else:
                                rec.write_raw(t, TOPIC_TYPES[t], stamp, cdr[t])
                out[how].append((time.perf_counter() - t0) / (n * len(TOPICS)))
    return {how: statistics.median(v) * 1e6 for how, v in out.items()}


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a live process, s (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _diag_counts(msgs: list[Any]) -> dict[str, int]:
    """Latest per-topic counts of the recorder's /diagnostics."""
    out: dict[str, int] = {}
    for d in msgs:
        for st in d.status:
            if st.hardware_id.startswith("bag_recorder"):
                out = {kv.key: int(kv.value) for kv in st.values if kv.value.isdigit()}
    return out


def record(duration: float, out: Path) -> dict[str, Any]:
    """Run the recorder and publisher processes; return counts, stamp check and CPU time."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from balance_estimators.bags.reader import BagReader

    node_script = ROOT / "balance_estimators" / "nodes" / "recorder_node.py"
    rec = subprocess.Popen(
        [sys.executable, str(node_script), "--ros-args", "-p", f"output_dir:={out}"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    pub = None
    rclpy.init()
    node = rclpy.create_node("bench_record")
    diags: list[Any] = []
    node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    rec_out = _common.Drain(rec)  # read to the end: a chatty node never blocks on the pipe
    try:
        rec_out.wait_for(" up", 60)
        cpu0 = _cpu_seconds(rec.pid)
        pub = subprocess.Popen(
            [sys.executable, __file__, "--publisher", str(duration)],
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        line = _common.Drain(pub).wait_for("RESULT ", duration + 120)
        result = json.loads(line.split("RESULT ", 1)[1])
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
            counts = _diag_counts(diags)
            if all(counts.get(t, 0) >= result["sent"][t] for t in TOPICS):
                break
        cpu = _cpu_seconds(rec.pid) - cpu0
        rec.send_signal(2)
        rec.wait(timeout=60)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for proc in (pub, rec):
            if proc is not None and proc.poll() is None:
                proc.send_signal(2)
                try:
                    proc.wait(30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
    if rec.returncode != 0:
        raise RuntimeError(f"bag_recorder exited with {rec.returncode}:\n{rec_out.text()}")
    bag = next(out.iterdir())
    stamps: dict[str, list[int]] = {t: [] for t in TOPICS}
    reader = BagReader(bag)
    for m in reader.messages(TOPICS):
        stamps[m.topic].append(m.msg.header.stamp.sec * 10**9 + m.msg.header.stamp.nanosec)
    return {
        "sent": result["sent"],
        "elapsed": result["elapsed"],
        "late": result["late"],
        "acked": result["acked"],
        "recorded": {t: len(v) for t, v in stamps.items()},
        "exact": {
            t: v == [1_000_000_000 + i * 1_000_000 for i in range(result["sent"][t])]
            for t, v in stamps.items()
        },
        "cpu": cpu,
        "bag": bag,
        "size": sum(f.stat().st_size for f in bag.iterdir()),
    }


def main(argv: list[str] | None = None) -> int:
    """Print published vs recorded per topic, drops, and the in-process floor."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="5 s stream instead of 60 s")
    parser.add_argument("--publisher", type=float, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.publisher is not None:
        publisher(args.publisher)
        return 0
    _common.ros_domain()
    duration = 5.0 if args.quick else 60.0
    print(
        f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs, "
        f"ROS domain {os.environ.get('ROS_DOMAIN_ID')}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        r = record(duration, Path(tmp))
        print(
            f"stream: {len(TOPICS)} topics x {RATE_HZ} Hz for {duration:.0f} s, sent in "
            f"{r['elapsed']:.2f} s ({r['late']} ticks > 5 ms late), all acknowledged: {r['acked']}"
        )
        print(f"{'topic':<20}{'published':>10}{'recorded':>10}{'dropped':>9}  stamps exact")
        dropped = 0
        for t in TOPICS:
            d = r["sent"][t] - r["recorded"][t]
            dropped += d
            print(f"{t:<20}{r['sent'][t]:>10}{r['recorded'][t]:>10}{d:>9}  {r['exact'][t]}")
        total = sum(r["recorded"].values())
        print(f"bag {r['bag'].name}: {r['size'] / 1e6:.1f} MB, {total} messages")
    per_node = r["cpu"] / max(total, 1) * 1e6
    fl = floor(n=1000 if args.quick else 5000, trials=3)
    print(f"recorder process CPU while recording: {per_node:.1f} us/message ({r['cpu']:.1f} s)")
    print(
        f"floor, in-process (median of 3): BagRecorder.write {fl['write']:.1f} us/message, "
        f"write_raw {fl['write_raw']:.1f} us/message"
    )
    print(f"dropped messages: {dropped}" + (" (zero)" if dropped == 0 else ""))
    return 0 if dropped == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
