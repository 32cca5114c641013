#!/usr/bin/env python3
"""The closed loop over ROS: sim_bridge + estimator_node + gait_node + tracking_node, in lockstep.

Each node runs as its own process (as ``launch/balance.launch.py`` starts them for live use),
talking over real DDS. The sim bridge runs with ``pacing: lockstep``,
``lockstep_steps_per_command: 5`` and ``publish_every: 5``: every ``/joint_commands`` message
advances the physics 5 ms and publishes the next state, so the loop

    sim state (t) → estimator_node → /balance/estimate (t) → gait_node → /gait/targets (t)
    → tracking_node → /joint_commands (t) → sim steps to t + 5 ms → …

runs at whatever speed the machine allows and is the in-process runner's tick sequence
(``balance_estimators.gait.runner``), only over DDS. This driver starts the four nodes, waits
until they are connected, kicks the loop with one ``/sim/step`` (again if no command comes
back: a node may not have discovered the sim yet), applies the ``--push`` es through
``/sim/apply_push`` when their time is reached, publishes each ``--cmd-vel`` on ``/cmd_vel``
when its time is reached (one at time 0 before the loop starts, so it holds from the first
tick), pauses the simulation at ``--duration`` and prints one JSON summary line: simulated and
wall time, ticks per wall second, the gait states entered, steps taken, the pelvis height
range and horizontal travel, whether the robot stayed up, and how often the loop had to be
re-kicked (a stall: no state for ``--stall-timeout`` wall seconds).

A run that fails — a node that does not come up or exits mid-run, ``--max-stalls`` stalls in
a row, no loop — still prints its summary line: what was reached (simulated time, ticks,
states, ...), ``error``, each node's exit code and last output lines (``node_output``); the
exit code is then 1.

Usage::

    .venv/bin/python scripts/ros_closed_loop.py --duration 3 --push 1.0 40 0
    .venv/bin/python scripts/ros_closed_loop.py --push 1.0 120 0   # 12 N·s: a recovery step
    .venv/bin/python scripts/ros_closed_loop.py --duration 6 --cmd-vel 0 0 0.1 0  # walk left

Run it on a ROS domain of its own (``ROS_DOMAIN_ID``) when other ROS processes share the
machine; the tests pick a free one (``test/conftest.py``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from balance_estimators.cli_types import positive_float, positive_int

ROOT = Path(__file__).resolve().parents[1]
STEPS_PER_TICK = 5
OUTPUT_LINES = 30
"""Last output lines of each node in the summary of a failed run."""
NODES: dict[str, tuple[str, list[str]]] = {
    "estimator_node": (
        "balance_estimators.nodes.estimator_node",
        # the gait's reference as in the in-process runner (see gait/runner.py Scenario)
        ["sfpe.angular_momentum:=measured", "publish.points:=false", "publish.markers:=false"],
    ),
    "gait_node": ("balance_estimators.nodes.gait_node", []),
    "tracking_node": ("balance_estimators.nodes.tracking_node", []),
    "sim_bridge": (
        "sim_bridge.node",
        [f"lockstep_steps_per_command:={STEPS_PER_TICK}", f"publish_every:={STEPS_PER_TICK}"],
    ),
}


class NodeDiedError(RuntimeError):
    """A node process exited while the loop needed it."""


class NodeProcess:
    """One node executable; its output is read by a thread (a full pipe would block it)."""

    def __init__(self, name: str, module: str, params: Sequence[str]) -> None:
        args = [sys.executable, "-m", module, "--ros-args"]
        for p in params:
            args += ["-p", p]
        self.name = name
        self.lines: list[str] = []
        self.proc = subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=ROOT
        )
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip())

    def up(self) -> bool:
        return any(" up" in line for line in self.lines)

    def stop(self) -> int:
        """SIGINT, then kill after 10 s; returns the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(2)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._reader.join(timeout=2)
        return int(self.proc.returncode)


def run(
    duration: float,
    pushes: Sequence[tuple[float, float, float]],
    start_timeout: float = 120.0,
    stall_timeout: float = 10.0,
    pacing: str = "lockstep",
    cmd_vel: Sequence[tuple[float, float, float, float]] = (),
    max_stalls: int = 5,
) -> dict[str, Any]:
    """Start the graph, run the loop for ``duration`` simulated seconds; the summary dict.

    ``pushes``: (start time [s], force x [N], force y [N]) of 0.1 s pushes at the torso. In
    lockstep they go to the sim bridge as its ``push_script`` (applied on the step grid, so the
    run is deterministic and equals the in-process runner's); otherwise through
    ``/sim/apply_push`` when the time is reached.
    ``pacing``: the sim bridge's; "realtime" runs without kicks (the sim steps on its own), and
    times (duration, pushes) count from the sim time when the graph is complete.
    ``cmd_vel``: (time [s], linear x, linear y [m/s], angular z [rad/s]) published on
    ``/cmd_vel`` when the time is reached (at time ≤ 0: before the loop starts). Over DDS a
    later command takes effect at the tick it arrives, not on the step grid.
    ``max_stalls``: stalls in a row (lockstep: no state for ``stall_timeout`` wall seconds
    after a re-kick) after which the run gives up.

    A run that fails (a node dead at start-up or mid-run, the graph or the loop not starting,
    ``max_stalls`` reached, an interrupt) does not raise: the summary then holds ``error``,
    what was reached (``sim_time``, ``ticks``, ``commands``, ``states``, ...), and each node's
    last output lines (``node_output``), next to ``exit_codes`` and ``tracebacks``.
    """
    import tempfile

    import numpy as np
    import rclpy
    from balance_msgs.msg import GaitTargets
    from balance_msgs.srv import ApplyPush, StepSim
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Twist, WrenchStamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_srvs.srv import SetBool

    procs: list[NodeProcess] = []
    rclpy.init()
    node = rclpy.create_node("ros_closed_loop_driver")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    odom: list[tuple[int, float]] = []
    odom_xy: list[tuple[float, float]] = []
    states: list[tuple[str, float]] = []  # (state, first tick in it [s])
    steps_taken = [0]
    commands = [0]
    received: dict[int, float] = {}  # state stamp → wall time its odometry arrived here
    latency: list[float] = []  # wall s from a state's arrival to its command's, here
    diagnostics: dict[str, dict[str, str]] = {}

    def stamp_of(msg: Any) -> int:
        return int(msg.header.stamp.sec) * 10**9 + int(msg.header.stamp.nanosec)

    def on_odom(msg: Any) -> None:
        odom.append((stamp_of(msg), msg.pose.pose.position.z))
        odom_xy.append((msg.pose.pose.position.x, msg.pose.pose.position.y))
        received[stamp_of(msg)] = time.monotonic()

    def on_command(msg: Any) -> None:
        commands[0] += 1
        t = received.pop(stamp_of(msg), None)
        if t is not None:
            latency.append(time.monotonic() - t)

    published_pushes: list[dict[str, Any]] = []

    def on_push(msg: Any) -> None:
        f = msg.wrench.force
        if f.x or f.y or f.z:  # the start sample (the end sample has zero force)
            published_pushes.append(
                {
                    "time": stamp_of(msg) * 1e-9,
                    "force": [f.x, f.y, f.z],
                    "body": msg.header.frame_id,
                }
            )

    def on_diagnostics(msg: Any) -> None:
        for st in msg.status:
            diagnostics[st.name] = {kv.key: kv.value for kv in st.values}

    def on_targets(msg: Any) -> None:
        if not states or states[-1][0] != msg.state:
            t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            states.append((msg.state, t))
            if msg.state == "Settle":
                steps_taken[0] += 1

    node.create_subscription(Odometry, "/base_odom", on_odom, qos)
    node.create_subscription(GaitTargets, "/gait/targets", on_targets, qos)
    node.create_subscription(JointState, "/joint_commands", on_command, qos)
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
    node.create_subscription(WrenchStamped, "/sim/push", on_push, 10)
    lockstep = pacing == "lockstep"
    script_dir = tempfile.TemporaryDirectory(prefix="ros_closed_loop_")
    script = Path(script_dir.name) / "pushes.yaml"
    script.write_text(
        "pushes:\n"
        + "".join(
            f"  - {{time: {t!r}, body: torso, force: [{fx!r}, {fy!r}, 0.0], duration: 0.1}}\n"
            for t, fx, fy in (pushes if lockstep else ())
        )
        if lockstep and pushes
        else "pushes: []\n"
    )
    step = node.create_client(StepSim, "/sim/step")
    apply_push = node.create_client(ApplyPush, "/sim/apply_push")
    pause = node.create_client(SetBool, "/sim/pause")
    cmd_pub = node.create_publisher(Twist, "/cmd_vel", 10)

    def twist(vx: float, vy: float, wz: float) -> Any:
        msg = Twist()
        msg.linear.x, msg.linear.y, msg.angular.z = float(vx), float(vy), float(wz)
        return msg

    def check_nodes() -> None:
        """NodeDiedError when a node process has exited (every spin: the loop never waits on a
        dead node)."""
        for p in procs:
            if (code := p.proc.poll()) is not None:
                at = f" at sim time {(odom[-1][0] - sim_t0) * 1e-9:.3f} s" if odom else ""
                raise NodeDiedError(f"{p.name} exited with code {code}{at}")

    def spin(t: float = 0.01) -> None:
        check_nodes()
        rclpy.spin_once(node, timeout_sec=t)

    def call(client: Any, request: Any, timeout: float = 30.0) -> Any:
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            spin()
        return future.result() if future.done() else None

    summary: dict[str, Any] = {}
    sim_t0 = 0
    kicks = stalls = 0
    try:
        t_start = time.monotonic()
        for name, (module, params) in NODES.items():
            extra = [f"pacing:={pacing}", f"push_script:={script}"] if name == "sim_bridge" else []
            procs.append(NodeProcess(name, module, [*params, *extra]))
        while not all(p.up() for p in procs):
            dead = [p.name for p in procs if p.proc.poll() is not None]
            if dead or time.monotonic() - t_start > start_timeout:
                raise RuntimeError(f"nodes did not come up (dead: {dead})")
            spin(0.1)
        graph = {
            "/joint_states": 3,  # estimator, gait, tracking
            "/base_odom": 4,  # + this driver
            "/foot_contacts": 3,
            "/balance/estimate": 1,
            "/balance/estimate_walking": 1,  # gait (input.walking_estimate)
            "/gait/targets": 2,  # tracking + this driver
            "/joint_commands": 2,  # sim + this driver
        }
        if cmd_vel:
            graph["/cmd_vel"] = 1  # gait
        while not all(node.count_subscribers(t) >= n for t, n in graph.items()) or not all(
            c.service_is_ready() for c in (step, apply_push, pause)
        ):
            if time.monotonic() - t_start > start_timeout:
                raise RuntimeError(
                    f"graph incomplete: { {t: node.count_subscribers(t) for t in graph} }"
                )
            spin(0.1)
        t_up = time.monotonic() - t_start
        end_time = time.monotonic() + 1.0  # let the nodes' own discovery finish too
        while time.monotonic() < end_time:
            spin(0.05)
        commands_todo = sorted(cmd_vel)
        if commands_todo and commands_todo[0][0] <= 0.0:
            cmd_pub.publish(twist(*commands_todo.pop(0)[1:]))
            end_time = time.monotonic() + 0.5  # delivered before the first tick
            while time.monotonic() < end_time:
                spin(0.05)
        t0 = time.monotonic()
        sim_t0 = odom[-1][0] if odom else 0
        i0 = len(odom) - 1 if odom else 0
        while lockstep and commands[0] == 0:
            # The first state can miss a node whose discovery of the sim is not complete (then
            # no command comes back): kick again. Later states are reliable. The first kicks
            # republish the state at t = 0 (steps = 0), so that the loop starts where the
            # in-process runner starts; only if that does not get through do they step.
            if kicks == 5:
                raise RuntimeError("the loop did not start: no /joint_commands after 5 kicks")
            call(step, StepSim.Request(steps=0 if kicks < 3 else STEPS_PER_TICK))
            kicks += 1
            deadline = time.monotonic() + 3.0
            while commands[0] == 0 and time.monotonic() < deadline:
                spin()
        last_n, last_t, in_a_row = 0, time.monotonic(), 0
        todo = [] if lockstep else sorted(pushes)
        applied: list[dict[str, Any]] = []
        # realtime/fast: the sim ran while the graph came up; times count from here
        end_ns = sim_t0 + round(duration * 1e9)
        while not odom or odom[-1][0] < end_ns:
            spin()
            if len(odom) != last_n:
                last_n, last_t, in_a_row = len(odom), time.monotonic(), 0
            elif lockstep and time.monotonic() - last_t > stall_timeout:
                if in_a_row == max_stalls:
                    raise RuntimeError(
                        f"the loop stalled: no state for {stall_timeout:g} s after each of "
                        f"{max_stalls} re-kicks"
                    )
                stalls += 1
                in_a_row += 1
                last_t = time.monotonic()
                call(step, StepSim.Request(steps=STEPS_PER_TICK))
            if commands_todo and odom and odom[-1][0] >= sim_t0 + round(commands_todo[0][0] * 1e9):
                cmd_pub.publish(twist(*commands_todo.pop(0)[1:]))
            if todo and odom and odom[-1][0] >= sim_t0 + round(todo[0][0] * 1e9):
                t_push, fx, fy = todo.pop(0)
                req = ApplyPush.Request(body="torso", duration=0.1)
                req.force.x, req.force.y = fx, fy
                res = call(apply_push, req)
                applied.append(
                    {
                        "time": t_push,
                        "force": [fx, fy, 0.0],
                        "accepted": bool(res and res.accepted),
                        "message": res.message if res else "no answer",
                    }
                )
        call(pause, SetBool.Request(data=True))
        wall = time.monotonic() - t0
        end = time.monotonic() + 1.5  # the nodes' last /diagnostics (1 s period)
        while time.monotonic() < end:
            spin(0.05)
        lat = np.asarray(latency) * 1e3
        window = [(t, z) for t, z in odom if t >= sim_t0]
        heights = [z for _, z in window]
        z0 = heights[0]
        summary = {
            "sim_time": (odom[-1][0] - sim_t0) * 1e-9,
            "wall_time": wall,
            "start_up": t_up,
            "start_sim_time": sim_t0 * 1e-9,
            "ticks": len(window),
            "ticks_per_wall_s": len(window) / wall,
            "real_time_factor": (odom[-1][0] - sim_t0) * 1e-9 / wall,
            "pacing": pacing,
            "latency_ms": {
                "median": float(np.median(lat)) if len(lat) else None,
                "p99": float(np.percentile(lat, 99)) if len(lat) else None,
                "max": float(lat.max()) if len(lat) else None,
            },
            "diagnostics": {
                k: v for k, v in diagnostics.items() if k.startswith(("gait_node", "tracking"))
            },
            "commands": commands[0],
            "states": states,
            "steps_taken": steps_taken[0],
            "pelvis_height": {"start": z0, "min": min(heights), "end": heights[-1]},
            "pelvis_travel": [odom_xy[-1][k] - odom_xy[i0][k] for k in (0, 1)],
            "survived": min(heights) > 0.7 * z0,
            "final_state": states[-1][0] if states else None,
            "pushes": applied,
            "published_pushes": published_pushes,
            "kicks": kicks,
            "stalls": stalls,
        }
    except (Exception, KeyboardInterrupt) as exc:
        # what was reached, for the report of the failed run
        reached = [z for t, z in odom if t >= sim_t0]
        summary = {
            "error": f"{type(exc).__name__}: {exc}",
            "sim_time": (odom[-1][0] - sim_t0) * 1e-9 if odom else None,
            "ticks": len(reached),
            "pacing": pacing,
            "commands": commands[0],
            "states": states,
            "steps_taken": steps_taken[0],
            "pelvis_height": (
                {"start": reached[0], "min": min(reached), "end": reached[-1]} if reached else None
            ),
            "published_pushes": published_pushes,
            "kicks": kicks,
            "stalls": stalls,
        }
    finally:
        script_dir.cleanup()
        node.destroy_node()
        rclpy.try_shutdown()
        codes = {p.name: p.stop() for p in procs}
        summary["exit_codes"] = codes
        summary["tracebacks"] = [p.name for p in procs if any("Traceback" in x for x in p.lines)]
        if "error" in summary:
            summary["node_output"] = {p.name: p.lines[-OUTPUT_LINES:] for p in procs}
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated seconds")
    ap.add_argument(
        "--push",
        nargs=3,
        type=float,
        action="append",
        metavar=("TIME", "FX", "FY"),
        help="a 0.1 s push at the torso: start [s], force x, y [N] (repeatable)",
    )
    ap.add_argument(
        "--cmd-vel",
        nargs=4,
        type=float,
        action="append",
        metavar=("TIME", "VX", "VY", "WZ"),
        help="publish /cmd_vel at this sim time [s]: linear x, y [m/s], angular z [rad/s] "
        "(heading frame; repeatable; time 0 = from the first tick)",
    )
    ap.add_argument(
        "--stall-timeout", type=positive_float, default=10.0, help="wall s without a state"
    )
    ap.add_argument(
        "--max-stalls",
        type=positive_int,
        default=5,
        help="stalls in a row after which the run fails (lockstep)",
    )
    ap.add_argument(
        "--pacing",
        choices=("lockstep", "realtime", "fast"),
        default="lockstep",
        help="sim pacing (realtime/fast: no kick, the sim steps on its own)",
    )
    a = ap.parse_args(argv)
    pushes = [tuple(p) for p in (a.push or [])]
    commands = [(t, vx, vy, wz) for t, vx, vy, wz in (a.cmd_vel or [])]
    summary = run(
        a.duration,
        pushes,
        stall_timeout=a.stall_timeout,
        pacing=a.pacing,
        cmd_vel=commands,
        max_stalls=a.max_stalls,
    )
    print(json.dumps(summary), flush=True)
    if "error" in summary:
        print(f"ros_closed_loop: the run failed: {summary['error']}", file=sys.stderr)
        return 1
    return 0 if summary.get("survived") else 1


if __name__ == "__main__":
    sys.exit(main())
