"""estimator_node fed at 1 kHz from another process: drops and input-stamp → estimate latency.

A publisher in this process replays a pushed-biped trajectory (from the in-process MuJoCo
simulation) as /joint_states, /base_odom and /foot_contacts at 1 kHz, stamped with the wall
clock at publication; the node runs as its own process; this process also subscribes to
/balance/estimate and measures, per estimate, receive time − input stamp (which includes the
DDS hop back). Floor measured in the same run: the library's ``BalanceEstimator.estimate`` on the
same states, and the cost of converting + publishing the three input messages.

    .venv/bin/python benchmarks/bench_estimator_node.py [--seconds 60] [--quick]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="duration of the 1 kHz stream")
    parser.add_argument("--rate", type=float, default=1000.0, help="input rate, Hz")
    parser.add_argument("--quick", action="store_true", help="5 s instead of 60 s")
    args = parser.parse_args()
    seconds = 5.0 if args.quick else args.seconds
    os.environ.setdefault("ROS_DOMAIN_ID", "91")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)

    import numpy as np
    import rclpy
    from balance_msgs.msg import BalanceEstimate, FootContacts
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from balance_estimators.bags.convert import foot_contacts_msg, joint_state_msg, odometry_msg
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

    est = estimator_from_yaml(ROOT / "config" / "estimator.yaml")
    est.warm_up()
    lib = []
    for (qpos, qvel), s in zip(truth, states, strict=True):
        rs = mujoco_to_pinocchio(est.robot, qpos, qvel)
        t0 = time.perf_counter()
        est.estimate(rs.q, rs.v, s.contacts.in_contact, s.contacts.cop)
        lib.append(time.perf_counter() - t0)

    node = subprocess.Popen(
        [sys.executable, str(ROOT / "balance_estimators/nodes/estimator_node.py"), "--ros-args", "-p", "publish.markers:=false"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    assert node.stdout is not None
    for line in node.stdout:
        if " up" in line:
            break
    rclpy.init()
    n = rclpy.create_node("bench_estimator_node")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pj = n.create_publisher(JointState, "/joint_states", qos)
    po = n.create_publisher(Odometry, "/base_odom", qos)
    pf = n.create_publisher(FootContacts, "/foot_contacts", qos)
    latencies: list[float] = []

    def on_estimate(msg: BalanceEstimate) -> None:
        stamp = msg.header.stamp.sec * 1e9 + msg.header.stamp.nanosec
        latencies.append((time.time_ns() - stamp) * 1e-9)

    n.create_subscription(BalanceEstimate, "/balance/estimate", on_estimate, qos)
    deadline = time.monotonic() + 20
    while pj.get_subscription_count() == 0 and time.monotonic() < deadline:
        rclpy.spin_once(n, timeout_sec=0.05)

    period = 1.0 / args.rate
    total = int(seconds * args.rate)
    pub_cost = []
    t_next = time.monotonic()
    for i in range(total):
        s = states[i % len(states)]
        stamp = time.time_ns()
        t0 = time.perf_counter()
        po.publish(to_ros(Odometry, odometry_msg(s.base, stamp)))
        pf.publish(to_ros(FootContacts, foot_contacts_msg(s.contacts, stamp)))
        pj.publish(to_ros(JointState, joint_state_msg(s.joints, stamp)))
        pub_cost.append(time.perf_counter() - t0)
        t_next += period
        while True:
            rclpy.spin_once(n, timeout_sec=0.0)
            if time.monotonic() >= t_next:
                break
    end = time.monotonic() + 5.0
    while len(latencies) < total and time.monotonic() < end:
        rclpy.spin_once(n, timeout_sec=0.05)
    lat = np.array(latencies) * 1e3
    print(
        f"estimator_node at {args.rate:.0f} Hz for {seconds:.0f} s (biped), machine: {os.cpu_count()} cores, "
        f"load {os.getloadavg()[0]:.1f}"
    )
    print(f"  inputs published       {total}")
    print(f"  estimates received     {len(latencies)}  (dropped {total - len(latencies)})")
    if len(lat):
        print(
            f"  latency stamp→estimate median {np.median(lat):.3f} ms, p99 {np.percentile(lat, 99):.3f} ms, "
            f"max {lat.max():.3f} ms"
        )
    print(
        f"  floor: library estimate median {statistics.median(lib) * 1e6:.1f} us; "
        f"convert+publish of the 3 inputs median {statistics.median(pub_cost) * 1e6:.1f} us"
    )
    n.destroy_node()
    rclpy.shutdown()
    node.send_signal(2)
    try:
        node.wait(timeout=20)
    except subprocess.TimeoutExpired:
        print("  (the node did not exit on SIGINT within 20 s: killed)")
        node.kill()
    return 0 if len(latencies) == total else 1


if __name__ == "__main__":
    sys.exit(main())
