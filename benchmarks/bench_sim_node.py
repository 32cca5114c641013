"""Real-time factor of the sim_bridge ROS node (fast pacing) and of the in-process lockstep API,
each against raw ``mujoco.mj_step`` on the same model, measured in the same run.

* raw floor: ``mujoco.mj_step`` on the biped with the servos holding (the API's model);
  RTF = Δt / (time per step).
* in-process lockstep: ``Simulation.step()`` + ``contacts()`` every step (what a 1 kHz
  publisher needs), and ``step()`` + ``state()``; ratio = raw time / API time.
* node: ``sim_bridge`` started as a subprocess with ``pacing:=fast`` publishing every topic
  every step (/joint_states, /base_odom, /foot_contacts, /clock at 1 kHz sim time); this
  process is the subscriber in another process: it records ``/sim/status`` (sim time) on
  arrival and counts /joint_states (raw, not deserialized). RTF = Δ sim time / Δ wall time
  over windows; also the round-trip latency of a service call (``/sim/step``, refused
  while running) to show the stepping loop leaves the executor free. Target ≥ 5× real time.
  Run three times: with this process subscribed to /joint_states (reliable, as the estimator
  is), with no reader of the state topics (DDS then skips delivery), and with a reader but
  Fast DDS's asynchronous publication mode (opt-in: it can drop samples in long bursts).

Figures are medians over trials/windows (the in-process ones over the trials run before and
after the node, pooled); the load average is printed since the machine is shared. The node
runs on a ROS domain of its own (the test suite's lock scheme, ``_common.ros_domain``).
Usage: ``python benchmarks/bench_sim_node.py [--quick]``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, ROOT / "benchmarks"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))
_common = importlib.import_module("_common")  # benchmarks/_common.py (see its docstring)

import mujoco  # noqa: E402

from sim_bridge.sim import Simulation  # noqa: E402

__all__ = ["main"]

TARGET_NODE_RTF = 5.0
TARGET_API_RATIO = 0.5


def _per_step(fn: Callable[[], None], steps: int) -> float:
    """Mean wall time of one call of ``fn`` over ``steps`` calls, s."""
    t0 = time.perf_counter()
    for _ in range(steps):
        fn()
    return (time.perf_counter() - t0) / steps


def in_process(trials: int, steps: int) -> dict[str, list[float]]:
    """Seconds per step of raw mj_step and of the lockstep API variants, one per trial."""
    raw_sim = Simulation("biped")
    m, d = raw_sim.model, raw_sim.data
    sims = {"contacts": Simulation("biped"), "state": Simulation("biped")}

    def raw() -> None:
        mujoco.mj_step(m, d)

    def api_contacts() -> None:
        s = sims["contacts"]
        s.step()
        s.contacts()

    def api_state() -> None:
        s = sims["state"]
        s.step()
        s.state()

    variants = {"raw": raw, "step+contacts": api_contacts, "step+state": api_state}
    out: dict[str, list[float]] = {k: [] for k in variants}
    for fn in variants.values():
        _per_step(fn, 200)
    for _ in range(trials):
        for k, fn in variants.items():
            out[k].append(_per_step(fn, steps))
    return out


def node_rtf(
    windows: int, window: float, subscribe_state: bool = True, asynchronous: bool = False
) -> tuple[list[float], float, list[float]]:
    """(RTF per window, /joint_states received per wall s, service latencies in s).

    ``subscribe_state``: also subscribe /joint_states (a matched reliable reader, as the
    estimator is); without it only /sim/status is read, which isolates DDS delivery cost.
    ``asynchronous``: start the node with ``RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS``.
    """
    import rclpy
    from balance_msgs.srv import StepSim
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    _common.ros_domain()  # before rclpy: the node process inherits it (no-op once set)
    exe = Path(sys.prefix) / "lib" / "balance_estimation" / "sim_bridge"
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "sim_bridge.node"]
    proc = subprocess.Popen(
        [*cmd, "--ros-args", "-p", "pacing:=fast", "-p", "status_period:=0.1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        cwd=ROOT,
        env=dict(os.environ, RMW_FASTRTPS_PUBLICATION_MODE="ASYNCHRONOUS")
        if asynchronous
        else None,
    )
    rclpy.init()
    node = rclpy.create_node("bench_sim_node_subscriber")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    status: list[tuple[float, float]] = []
    count = [0]

    def on_status(msg: DiagnosticStatus) -> None:
        vals = {kv.key: kv.value for kv in msg.values}
        status.append((time.perf_counter(), float(vals["sim_time"])))

    def on_joints(_: bytes) -> None:
        count[0] += 1

    node.create_subscription(DiagnosticStatus, "/sim/status", on_status, 10)
    if subscribe_state:
        node.create_subscription(
            JointState,
            "/joint_states",
            on_joints,
            QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE),
            raw=True,
        )
    client = node.create_client(StepSim, "/sim/step")
    try:
        if not client.wait_for_service(timeout_sec=60.0):
            raise RuntimeError("sim_bridge did not come up")
        t_end = time.perf_counter() + 1.0  # let discovery settle
        while time.perf_counter() < t_end:
            ex.spin_once(timeout_sec=0.01)
        status.clear()
        count[0] = 0
        t0 = time.perf_counter()
        latencies: list[float] = []
        rtfs: list[float] = []
        for _ in range(windows):
            start = len(status)
            t_end = time.perf_counter() + window
            while time.perf_counter() < t_end:
                ex.spin_once(timeout_sec=0.01)
            seg = status[start:]
            if len(seg) >= 2:
                rtfs.append((seg[-1][1] - seg[0][1]) / (seg[-1][0] - seg[0][0]))
            t_call = time.perf_counter()
            fut = client.call_async(StepSim.Request(steps=1))
            while not fut.done():
                ex.spin_once(timeout_sec=0.01)
            latencies.append(time.perf_counter() - t_call)
        received = count[0] / (time.perf_counter() - t0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        proc.send_signal(2)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return rtfs, received, latencies


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures; returns 0."""
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short run (fewer, shorter trials)")
    args = ap.parse_args(argv)
    trials, steps = (5, 500) if args.quick else (15, 2000)
    windows, window = (4, 1.0) if args.quick else (10, 2.0)
    dt = 1e-3
    domain = _common.ros_domain()
    print(
        f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores, "
        f"ROS domain {domain}"
    )
    before = in_process(trials, steps)
    rtfs, received, lat = node_rtf(windows, window)
    bare, _, _ = node_rtf(windows, window, subscribe_state=False)
    asyn, _, _ = node_rtf(windows, window, asynchronous=True)
    after = in_process(trials, steps)
    # in-process figures: median of the trials before and after the node runs, pooled
    med = {k: statistics.median(before[k] + after[k]) for k in before}
    raw = med["raw"]
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print(
        f"in-process rows: median of {2 * trials} trials ({trials} before, {trials} after the node)"
    )
    print(f"{'variant':<28} {'us/step':>9} {'RTF':>8} {'vs raw':>7}")
    print(f"{'raw mj_step (floor)':<28} {raw * 1e6:9.2f} {dt / raw:8.1f} {1.0:7.2f}")
    for k in ("step+contacts", "step+state"):
        t = med[k]
        print(f"{'api lockstep ' + k:<28} {t * 1e6:9.2f} {dt / t:8.1f} {raw / t:7.2f}")
    if rtfs:
        rtf = statistics.median(rtfs)
        t_node = dt / rtf
        print(f"{'node fast, all topics':<28} {t_node * 1e6:9.2f} {rtf:8.1f} {raw / t_node:7.2f}")
        ok = "meets" if rtf >= TARGET_NODE_RTF else "BELOW"
        print(
            f"node RTF median {rtf:.2f} (windows min {min(rtfs):.2f}, max {max(rtfs):.2f}); "
            f"{ok} the {TARGET_NODE_RTF:g}x target"
        )
    if bare:
        rtf0 = statistics.median(bare)
        t0 = dt / rtf0
        print(f"{'node fast, no state reader':<28} {t0 * 1e6:9.2f} {rtf0:8.1f} {raw / t0:7.2f}")
    if asyn:
        rtf1 = statistics.median(asyn)
        t1 = dt / rtf1
        print(f"{'node fast, async DDS writes':<28} {t1 * 1e6:9.2f} {rtf1:8.1f} {raw / t1:7.2f}")
    print(f"/joint_states received by the subscriber: {received:.0f} msg/s (wall)")
    lat_ms = sorted(x * 1e3 for x in lat)
    print(
        f"service round trip while running: median {statistics.median(lat_ms):.1f} ms, "
        f"max {lat_ms[-1]:.1f} ms"
    )
    ratio = raw / med["step+contacts"]
    print(f"api step+contacts ratio {ratio:.2f} (target >= {TARGET_API_RATIO})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
