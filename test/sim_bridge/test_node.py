"""The sim_bridge ROS 2 node over real DDS: the node runs in a subprocess (the installed
executable, as ``ros2 run`` starts it), this process subscribes and calls its services.

Every comparison is against the in-process :class:`~sim_bridge.sim.Simulation` driven
through the same inputs; in lockstep the published float64s must equal it bit for bit.
One node per test class (class-scoped fixture), so nodes never share the test's domain.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
from balance_msgs.msg import FootContacts  # noqa: E402
from balance_msgs.srv import ApplyPush, StepSim  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from ros_util import wait_for  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from balance_estimators.errors import SimError  # noqa: E402
from sim_bridge.node import (  # noqa: E402
    PARAMS,
    StateEncoder,
    param_specs,
    state_messages,
)
from sim_bridge.sim import Simulation  # noqa: E402

pytestmark = pytest.mark.dds
EXE = Path(sys.prefix) / "lib" / "balance_estimation" / "sim_bridge"
DT_NS = 1_000_000
G = 9.81
PER_COMMAND = 5


def ns(stamp: Any) -> int:
    """A builtin_interfaces/Time in ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class NodeProcess:
    """The sim_bridge executable in a subprocess with ``--ros-args -p key:=value``."""

    def __init__(self, **params: Any) -> None:
        args = [str(EXE), "--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={v}"]
        self.proc = subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        self.lines: list[str] = []
        self._up = threading.Event()
        threading.Thread(target=self._drain, daemon=True).start()
        if not self._up.wait(30.0):
            self.close()
            raise RuntimeError("sim_bridge did not come up:\n" + "".join(self.lines))

    def _drain(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line)
            if " up:" in line:
                self._up.set()
        self._up.set()

    def close(self) -> int:
        """SIGINT, wait; the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return int(self.proc.returncode)


class Probe:
    """A node in this process recording everything sim_bridge publishes; service clients."""

    def __init__(self, name: str, state_topics: bool = True) -> None:
        self.node = rclpy.create_node(name)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        reliable = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
        best_effort = QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
        self.got: dict[str, list[Any]] = {}
        topics: list[tuple[str, Any, QoSProfile]] = [
            ("/clock", Clock, best_effort),
            ("/sim/push", WrenchStamped, reliable),
            ("/sim/status", DiagnosticStatus, reliable),
            ("/diagnostics", DiagnosticArray, reliable),
        ]
        if state_topics:
            topics += [
                ("/joint_states", JointState, reliable),
                ("/base_odom", Odometry, reliable),
                ("/foot_contacts", FootContacts, reliable),
            ]
        self.subs = []
        for topic, cls, qos in topics:
            self.got[topic] = []
            self.subs.append(self.node.create_subscription(cls, topic, self.got[topic].append, qos))
        self.commands = self.node.create_publisher(
            JointState, "/joint_commands", QoSProfile(depth=50)
        )
        self.clients = {
            "/sim/apply_push": self.node.create_client(ApplyPush, "/sim/apply_push"),
            "/sim/reset": self.node.create_client(Trigger, "/sim/reset"),
            "/sim/pause": self.node.create_client(SetBool, "/sim/pause"),
            "/sim/step": self.node.create_client(StepSim, "/sim/step"),
        }
        for c in self.clients.values():
            assert c.wait_for_service(timeout_sec=20.0)
        assert self.wait(
            lambda: (
                all(s.get_publisher_count() > 0 for s in self.subs)
                and self.commands.get_subscription_count() > 0
            )
        )

    def spin(self) -> None:
        self.executor.spin_once(timeout_sec=0.02)

    def wait(self, predicate: Callable[[], bool], timeout: float = 20.0) -> bool:
        return wait_for(predicate, self.spin, timeout)

    def call(self, name: str, request: Any) -> Any:
        fut = self.clients[name].call_async(request)
        assert self.wait(fut.done), f"{name} did not answer"
        return fut.result()

    def clear(self) -> None:
        for v in self.got.values():
            v.clear()

    def stamps(self, topic: str) -> list[int]:
        return [ns(m.header.stamp) for m in self.got[topic]]

    def wait_state(self, step: int) -> None:
        """Wait until the state of ``step`` arrived on all three state topics."""
        t = step * DT_NS
        assert self.wait(
            lambda: all(
                self.got[k] and ns(self.got[k][-1].header.stamp) >= t
                for k in ("/joint_states", "/base_odom", "/foot_contacts")
            )
        ), f"state of step {step} not received"

    def reset(self) -> None:
        """/sim/reset, then forget what was received before it."""
        assert self.call("/sim/reset", Trigger.Request()).success
        # the step-0 state is the last thing published before the response: once it is the
        # newest message on every state topic, nothing older is still in flight (FIFO)
        assert self.wait(
            lambda: all(
                self.got[k] and ns(self.got[k][-1].header.stamp) == 0
                for k in ("/joint_states", "/base_odom", "/foot_contacts")
            )
        ), "reset state not received"
        self.clear()

    def step(self, n: int) -> StepSim.Response:
        res = self.call("/sim/step", StepSim.Request(steps=n))
        assert res.success, res.message
        self.wait_state(int(res.step_count))
        return res

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()


@pytest.fixture(scope="module")
def ros() -> Iterator[None]:
    rclpy.init()
    yield
    rclpy.shutdown()


@pytest.fixture(scope="class")
def lockstep(ros: None) -> Iterator[Probe]:
    """A lockstep node stepping PER_COMMAND steps per /joint_commands message."""
    node = NodeProcess(pacing="lockstep", lockstep_steps_per_command=PER_COMMAND)
    probe = Probe("probe_lockstep")
    yield probe
    probe.close()
    rc = node.close()
    assert rc == 0 and "Traceback" not in "".join(node.lines), "".join(node.lines)


def ref_sim() -> Simulation:
    """The in-process reference with the node's defaults (same YAML)."""
    return Simulation("biped")


def base_of(odom: Odometry) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(position, quaternion wxyz, twist linear, twist angular) of an Odometry message."""
    p, o = odom.pose.pose.position, odom.pose.pose.orientation
    tl, ta = odom.twist.twist.linear, odom.twist.twist.angular
    return (
        np.array([p.x, p.y, p.z]),
        np.array([o.w, o.x, o.y, o.z]),
        np.array([tl.x, tl.y, tl.z]),
        np.array([ta.x, ta.y, ta.z]),
    )


def assert_state_equal(probe: Probe, k: int, sim: Simulation) -> None:
    """The published state of step ``k`` equals the in-process one bit for bit."""
    t = k * DT_NS
    js = next(m for m in probe.got["/joint_states"] if ns(m.header.stamp) == t)
    od = next(m for m in probe.got["/base_odom"] if ns(m.header.stamp) == t)
    fc = next(m for m in probe.got["/foot_contacts"] if ns(m.header.stamp) == t)
    ref = sim.joint_states()
    assert list(js.position) == ref.positions.tolist(), f"positions differ at step {k}"
    assert list(js.velocity) == ref.velocities.tolist(), f"velocities differ at step {k}"
    assert list(js.effort) == ref.efforts.tolist(), f"efforts differ at step {k}"
    b = sim.base_state()
    pos, quat, lin, ang = base_of(od)
    assert pos.tolist() == b.position.tolist() and quat.tolist() == b.orientation.tolist()
    assert lin.tolist() == b.linear_velocity_body.tolist()
    assert ang.tolist() == b.angular_velocity.tolist()
    con = sim.contacts()
    for f, F, cop in zip(fc.feet, con.forces, con.cops, strict=True):
        force, c = f.wrench.force, f.cop
        assert [force.x, force.y, force.z] == F.tolist() and [c.x, c.y, c.z] == cop.tolist()


def com_velocity(sim: Simulation, js: JointState, od: Odometry) -> np.ndarray:
    """Whole-body COM velocity (m/s, world) from a published state, via MuJoCo kinematics.

    The Odometry twist is in the pelvis frame (REP 105): v_world = R · twist.linear.
    """
    pos, quat, lin, ang = base_of(od)
    R = np.zeros(9)
    import mujoco

    mujoco.mju_quat2Mat(R, quat)
    sim.data.qpos[:7] = np.concatenate([pos, quat])
    sim.data.qpos[7:] = js.position
    sim.data.qvel[:6] = np.concatenate([R.reshape(3, 3) @ lin, ang])
    sim.data.qvel[6:] = js.velocity
    return sim.center_of_mass()[1]


@pytest.mark.usefixtures("ros")
class TestLockstep:
    """A lockstep node: content of every topic, services, commands, determinism."""

    def test_joint_states_names_and_order_match_the_model(self, lockstep: Probe) -> None:
        """/joint_states names are the model's joints in model order, and its positions,
        velocities and efforts are the in-process ones at the same step."""
        lockstep.reset()
        lockstep.step(3)
        sim = ref_sim()
        sim.step(3)
        js = lockstep.got["/joint_states"][-1]
        assert tuple(js.name) == sim.joint_names and len(js.name) == 14
        assert js.name[0] == "left_hip_yaw" and js.name[-1] == "right_ankle_roll"
        assert_state_equal(lockstep, 3, sim)

    def test_odometry_frames_and_twist_frame(self, lockstep: Probe) -> None:
        """/base_odom: world → pelvis; pose in world; twist in the pelvis frame (REP 105):
        linear = Rᵀ v_world, angular = ω_body, equal to the in-process values after a push
        sets the base moving and turning."""
        lockstep.reset()
        push = ApplyPush.Request(body="torso", duration=0.05)
        push.force.y, push.point.x = 120.0, 0.05
        assert lockstep.call("/sim/apply_push", push).accepted
        lockstep.step(80)
        sim = ref_sim()
        sim.apply_push("torso", [0.0, 120.0, 0.0], [0.05, 0.0, 0.0], 0.05)
        sim.step(80)
        od = lockstep.got["/base_odom"][-1]
        assert od.header.frame_id == "world" and od.child_frame_id == "pelvis"
        assert ns(od.header.stamp) == 80 * DT_NS
        b = sim.base_state()
        _, _, lin, ang = base_of(od)
        assert np.linalg.norm(b.linear_velocity) > 0.05  # moving: the frame matters
        assert np.linalg.norm(b.rotation @ lin - b.linear_velocity) < 1e-12
        assert lin.tolist() == b.linear_velocity_body.tolist()
        assert ang.tolist() == b.angular_velocity.tolist()
        assert not np.allclose(lin, b.linear_velocity, atol=1e-4)  # not the world frame

    def test_foot_contacts_carry_the_weight_at_rest(self, lockstep: Probe) -> None:
        """Standing at rest: Σ F_z over the feet = m g within 0.5 %, both feet in contact,
        COPs under the soles (y = ±0.07 m), torque about each COP has no tilting part."""
        lockstep.reset()
        lockstep.step(200)
        fc = lockstep.got["/foot_contacts"][-1]
        assert fc.header.frame_id == "world"
        assert [f.name for f in fc.feet] == ["left_foot", "right_foot"]
        mass = ref_sim().total_mass
        fz = sum(f.wrench.force.z for f in fc.feet)
        assert abs(fz - mass * G) / (mass * G) < 0.005, fz
        for f, y in zip(fc.feet, (0.07, -0.07), strict=True):
            assert f.in_contact
            assert abs(f.cop.y - y) < 0.01 and abs(f.cop.x) < 0.03
            assert math.hypot(f.wrench.torque.x, f.wrench.torque.y) < 1e-3 * f.wrench.force.z

    def test_clock_advances_with_sim_time(self, lockstep: Probe) -> None:
        """/clock carries the sim time of every published step: after N steps it reads
        N·Δt exactly (in ns), in order, equal to the state stamps."""
        lockstep.reset()
        res = lockstep.step(25)
        assert res.step_count == 25 and res.sim_time == pytest.approx(0.025, abs=1e-15)
        assert lockstep.wait(lambda: bool(lockstep.got["/clock"]))
        assert lockstep.wait(lambda: ns(lockstep.got["/clock"][-1].clock) == 25 * DT_NS)
        clocks = [ns(m.clock) for m in lockstep.got["/clock"]]
        assert clocks == sorted(clocks) and set(clocks) <= set(range(DT_NS, 26 * DT_NS, DT_NS))
        assert lockstep.stamps("/joint_states") == [k * DT_NS for k in range(1, 26)]

    def test_lockstep_trajectory_is_bit_identical_to_in_process(self, lockstep: Probe) -> None:
        """Commands (PER_COMMAND steps each), a push via the service and /sim/step give,
        at every one of the 90 steps, the same float64s as the in-process API driven with
        set_command/apply_push/step: bit-identical (same code, same order, one thread)."""
        lockstep.reset()
        sim = ref_sim()
        q0 = sim.joint_states().positions
        names = ["left_knee", "right_knee", "left_hip_pitch", "right_hip_pitch"]
        idx = [sim.joint_names.index(n) for n in names]
        refs: dict[int, Any] = {}

        def ref_steps(n: int) -> None:
            for _ in range(n):
                sim.step()
                refs[sim.step_count] = (
                    sim.joint_states(),
                    sim.base_state(),
                    sim.contacts(),
                )

        for i in range(8):
            target = (q0[idx] + 0.1 * math.sin(0.7 * i)).tolist()
            vel = [0.2 * math.cos(i)] * 4
            lockstep.commands.publish(JointState(name=names, position=target, velocity=vel))
            sim.set_command(target, names, vel)
            ref_steps(PER_COMMAND)
            lockstep.wait_state(sim.step_count)
            if i == 3:
                push = ApplyPush.Request(body="torso", duration=0.02)
                push.force.x, push.force.y, push.point.z = 40.0, -60.0, 0.1
                assert lockstep.call("/sim/apply_push", push).accepted
                sim.apply_push("torso", [40.0, -60.0, 0.0], [0.0, 0.0, 0.1], 0.02)
        lockstep.step(25)
        lockstep.step(25)
        ref_steps(50)
        assert sim.step_count == 90
        for k, (js, b, con) in refs.items():
            msg = next(m for m in lockstep.got["/joint_states"] if ns(m.header.stamp) == k * DT_NS)
            od = next(m for m in lockstep.got["/base_odom"] if ns(m.header.stamp) == k * DT_NS)
            fc = next(m for m in lockstep.got["/foot_contacts"] if ns(m.header.stamp) == k * DT_NS)
            assert list(msg.position) == js.positions.tolist(), k
            assert list(msg.velocity) == js.velocities.tolist(), k
            assert list(msg.effort) == js.efforts.tolist(), k
            pos, quat, lin, ang = base_of(od)
            assert pos.tolist() == b.position.tolist() and quat.tolist() == b.orientation.tolist()
            assert lin.tolist() == b.linear_velocity_body.tolist(), k
            assert ang.tolist() == b.angular_velocity.tolist(), k
            for f, F in zip(fc.feet, con.forces, strict=True):
                assert [f.wrench.force.x, f.wrench.force.y, f.wrench.force.z] == F.tolist(), k
        assert len(lockstep.got["/joint_states"]) == 90

    def test_apply_push_is_published_and_changes_momentum(self, lockstep: Probe) -> None:
        """An accepted push is published on /sim/push at its start (stamp, body, world
        force) and ends with a zero sample; from the published states, Δ(linear momentum)
        over the push = impulse + Σ published contact forces·Δt + m g T (within 2 %)."""
        lockstep.reset()
        lockstep.step(10)
        push = ApplyPush.Request(body="torso", duration=0.1)
        push.force.y = 50.0
        res = lockstep.call("/sim/apply_push", push)
        assert res.accepted and res.impulse == pytest.approx(5.0, rel=1e-12), res.message
        assert lockstep.wait(lambda: len(lockstep.got["/sim/push"]) >= 1)
        start = lockstep.got["/sim/push"][0]
        assert ns(start.header.stamp) == 10 * DT_NS and start.header.frame_id == "torso"
        assert [start.wrench.force.x, start.wrench.force.y, start.wrench.force.z] == [0, 50, 0]
        for _ in range(10):  # chunks shorter than the writers' KEEP_LAST depth (50)
            lockstep.step(30)
        assert lockstep.wait(lambda: len(lockstep.got["/sim/push"]) >= 2)
        end = lockstep.got["/sim/push"][1]
        assert ns(end.header.stamp) == 110 * DT_NS and end.wrench.force.y == 0.0
        sim = ref_sim()
        js = {ns(m.header.stamp): m for m in lockstep.got["/joint_states"]}
        od = {ns(m.header.stamp): m for m in lockstep.got["/base_odom"]}
        v0 = com_velocity(sim, js[10 * DT_NS], od[10 * DT_NS])
        v1 = com_velocity(sim, js[310 * DT_NS], od[310 * DT_NS])
        ground = np.zeros(3)
        for m in lockstep.got["/foot_contacts"]:
            if 10 * DT_NS < ns(m.header.stamp) <= 310 * DT_NS:
                for f in m.feet:
                    ground += np.array([f.wrench.force.x, f.wrench.force.y, f.wrench.force.z])
        ground *= 1e-3
        gravity = np.array([0.0, 0.0, -G]) * sim.total_mass * 0.3
        dp = sim.total_mass * (v1 - v0)
        impulse = np.array([0.0, 5.0, 0.0])
        assert np.linalg.norm(dp - (impulse + ground + gravity)) / 5.0 < 0.02
        assert abs(dp[1]) > 0.5  # the push did change the momentum

    def test_bad_pushes_are_rejected_with_a_reason(self, lockstep: Probe) -> None:
        """Unknown body, negative/NaN/absurd/shorter-than-half-a-step duration, NaN/absurd
        force, a point over 1 m from the body: not accepted, the message names the problem,
        nothing is published on /sim/push, time does not move, and /diagnostics counts each
        reason (a 1e-5 s push is push_bad_duration, not push_invalid)."""
        lockstep.reset()
        cases: list[tuple[dict[str, Any], str]] = [
            ({"body": "tail"}, "not in the model"),
            ({"duration": -0.1}, "duration"),
            ({"duration": math.nan}, "duration"),
            ({"duration": 1e4}, "duration"),
            ({"fx": math.nan}, "finite"),
            ({"fx": 1e7}, "magnitude"),
            ({"duration": 1e-5}, "shorter than half a timestep"),
            ({"py": 5.0}, "<= 1 m; got 5 m"),
        ]
        for change, needle in cases:
            req = ApplyPush.Request(body=change.get("body", "torso"))
            req.duration = change.get("duration", 0.1)
            req.force.x = change.get("fx", 10.0)
            req.point.y = change.get("py", 0.0)
            res = lockstep.call("/sim/apply_push", req)
            assert not res.accepted and needle in res.message, (change, res.message)
            assert res.impulse == 0.0
        res = lockstep.step(1)
        assert res.step_count == 1 and not lockstep.got["/sim/push"]
        counts = self._diagnostics(
            lockstep,
            {
                "push_unknown_body": 1,
                "push_bad_duration": 4,
                "push_bad_force": 2,
                "push_bad_point": 1,
            },
        )
        assert "push_invalid" not in counts

    @staticmethod
    def _diagnostics(probe: Probe, minimum: dict[str, int]) -> dict[str, int]:
        """The sim_bridge /diagnostics counts, once a message has every count ≥ ``minimum``
        (published at 1 Hz, so an earlier one may predate the last inputs)."""
        out: dict[str, int] = {}

        def have() -> bool:
            for arr in reversed(probe.got["/diagnostics"]):
                for st in arr.status:
                    if st.hardware_id == "sim_bridge":
                        vals = {kv.key: int(kv.value) for kv in st.values if kv.value.isdigit()}
                        if all(vals.get(k, 0) >= n for k, n in minimum.items()):
                            out.update(vals)
                            return True
            return False

        assert probe.wait(have, timeout=10.0), f"no /diagnostics with counts >= {minimum}"
        return out

    def test_bad_joint_commands_are_rejected_and_harmless(self, lockstep: Probe) -> None:
        """Unknown names, wrong lengths and NaN on /joint_commands are dropped: each still
        advances PER_COMMAND steps with the previous command held, so the published
        trajectory equals the in-process one that never saw them (bit for bit); the
        reasons are counted on /diagnostics and a good command is then accepted."""
        lockstep.reset()
        sim = ref_sim()
        bad = [
            JointState(name=["left_knee", "tail_joint"], position=[0.3, 0.1]),
            JointState(name=["left_knee", "right_knee"], position=[0.3]),
            JointState(name=["left_knee"], position=[0.3], velocity=[0.1, 0.2]),
            JointState(name=["left_knee"], position=[math.nan]),
            JointState(name=["left_knee", "left_knee"], position=[0.3, 0.3]),
            JointState(position=[0.1] * 3),
        ]
        for k, msg in enumerate(bad):
            lockstep.commands.publish(msg)
            sim.step(PER_COMMAND)
            lockstep.wait_state((k + 1) * PER_COMMAND)
            assert_state_equal(lockstep, sim.step_count, sim)
        good = JointState(name=["left_knee"], position=[0.6])
        lockstep.commands.publish(good)
        sim.set_command([0.6], ["left_knee"])
        sim.step(PER_COMMAND)
        lockstep.wait_state(sim.step_count)
        assert_state_equal(lockstep, sim.step_count, sim)
        self._diagnostics(
            lockstep,
            {
                "command_unknown_joint": 1,
                "command_length": 3,
                "command_nonfinite": 1,
                "command_repeated_joint": 1,
                "ok_commands": 1,
            },
        )

    def test_out_of_range_commands_are_clipped_and_counted(self, lockstep: Probe) -> None:
        """A position target beyond a joint limit (4.3 rad on the knee, range [0, 2.3]) is
        clipped to it and counted as command_clamped; an effort beyond the force range (100
        N·m, limit 60) is passed on as in-process (the servo clamps its total output), not
        counted; an absurd one (1e11 rad: MuJoCo would ignore every control) is dropped as
        command_too_large, previous command held. The published trajectory equals the
        in-process one with the same commands, bit for bit."""
        lockstep.reset()
        sim = ref_sim()
        n = len(sim.joint_names)
        for msg, clipped in (
            (JointState(name=["left_knee"], position=[4.3]), True),
            (JointState(position=[1e11] + [0.0] * (n - 1)), False),
            (JointState(name=["right_knee"], position=[0.6], effort=[100.0]), False),
        ):
            lockstep.commands.publish(msg)
            if msg.name:
                got = sim.set_command(msg.position, msg.name, None, msg.effort)
                assert bool(got) == clipped
            sim.step(PER_COMMAND)
            lockstep.wait_state(sim.step_count)
            assert_state_equal(lockstep, sim.step_count, sim)
        knee = sim.joint_names.index("left_knee")
        assert sim.command.positions[knee] == 2.3
        assert sim.command.efforts[sim.joint_names.index("right_knee")] == 100.0
        self._diagnostics(lockstep, {"command_clamped": 1, "command_too_large": 1})

    def test_instability_resets_to_the_keyframe(self, lockstep: Probe) -> None:
        """An accepted push that makes MuJoCo unstable (10 kN at a 1 m lever on the 0.8 kg hip
        roll link): /sim/step answers success false with the reason, sim_unstable is
        counted, the push's end sample is published at the failing step, and the node is back
        at the keyframe (step 0 published), stepping exactly like a fresh simulation."""
        ref = ref_sim()
        ref.step(50)
        ref.apply_push("left_hip_roll_link", [1e4, 0.0, 0.0], [0.0, 0.0, 1.0], 1.0)
        with pytest.raises(SimError, match="unstable"):
            for _ in range(1000):
                ref.step()
        fail_step = ref.step_count
        lockstep.reset()
        lockstep.step(50)
        push = ApplyPush.Request(body="left_hip_roll_link", duration=1.0)
        push.force.x, push.point.z = 1e4, 1.0
        assert lockstep.call("/sim/apply_push", push).accepted
        res = lockstep.call("/sim/step", StepSim.Request(steps=1000))
        assert not res.success and "unstable" in res.message and "reset" in res.message
        assert res.step_count == 0 and res.sim_time == 0.0
        assert lockstep.wait(lambda: len(lockstep.got["/sim/push"]) >= 2)
        start, end = lockstep.got["/sim/push"]
        assert ns(start.header.stamp) == 50 * DT_NS and start.wrench.force.x == 1e4
        assert ns(end.header.stamp) == fail_step * DT_NS and end.wrench.force.x == 0.0
        lockstep.wait_state(0)
        self._diagnostics(lockstep, {"sim_unstable": 1})
        lockstep.clear()
        lockstep.step(5)
        sim = ref_sim()
        sim.step(5)
        assert_state_equal(lockstep, 5, sim)
        assert lockstep.stamps("/joint_states") == [k * DT_NS for k in range(1, 6)]

    def test_steps_per_command_above_max_step_request_is_refused(self, lockstep: Probe) -> None:
        """Setting lockstep_steps_per_command above max_step_request (10 000) at run time is
        refused with the reason (it would bypass the /sim/step limit)."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        client = lockstep.node.create_client(SetParameters, "/sim_bridge/set_parameters")
        assert client.wait_for_service(timeout_sec=10.0)
        try:
            msg = Parameter("lockstep_steps_per_command", value=1_000_000).to_parameter_msg()
            fut = client.call_async(SetParameters.Request(parameters=[msg]))
            assert lockstep.wait(fut.done)
            result = fut.result().results[0]
            assert not result.successful and "max_step_request (10000" in result.reason
            assert "got 1000000" in result.reason
        finally:
            lockstep.node.destroy_client(client)
        lockstep.reset()  # still PER_COMMAND steps per command
        lockstep.commands.publish(JointState(name=["left_knee"], position=[0.6]))
        lockstep.wait_state(PER_COMMAND)
        assert lockstep.stamps("/joint_states") == [k * DT_NS for k in range(1, PER_COMMAND + 1)]

    def test_paused_lockstep_applies_commands_without_stepping(self, lockstep: Probe) -> None:
        """Paused in lockstep, a /joint_commands message sets the targets but takes no step
        (the next /sim/step shows it); after resuming, commands step again."""
        lockstep.reset()
        assert lockstep.call("/sim/pause", SetBool.Request(data=True)).success
        try:
            lockstep.got["/diagnostics"].clear()  # a fresh count: every earlier input is in
            n0 = self._diagnostics(lockstep, {}).get("ok_commands", 0)
            lockstep.commands.publish(JointState(name=["left_knee"], position=[0.7]))
            self._diagnostics(lockstep, {"ok_commands": n0 + 1})  # applied, not stepped
            lockstep.step(3)
            assert lockstep.stamps("/joint_states") == [k * DT_NS for k in (1, 2, 3)]
            sim = ref_sim()
            sim.set_command([0.7], ["left_knee"])
            sim.step(3)
            assert_state_equal(lockstep, 3, sim)
        finally:
            assert lockstep.call("/sim/pause", SetBool.Request(data=False)).success
        lockstep.commands.publish(JointState(name=["left_knee"], position=[0.7]))
        lockstep.wait_state(3 + PER_COMMAND)

    def test_reset_returns_to_the_keyframe(self, lockstep: Probe) -> None:
        """After steps and a push, /sim/reset publishes step 0: the keyframe's joint angles
        and base pose exactly, zero velocity, /clock back to 0."""
        lockstep.reset()
        push = ApplyPush.Request(body="torso", duration=0.05)
        push.force.x = 80.0
        assert lockstep.call("/sim/apply_push", push).accepted
        lockstep.step(60)
        lockstep.clear()
        res = lockstep.call("/sim/reset", Trigger.Request())
        assert res.success and "standing" in res.message
        lockstep.wait_state(0)
        sim = ref_sim()
        assert_state_equal(lockstep, 0, sim)
        js = lockstep.got["/joint_states"][-1]
        assert not any(js.velocity)
        assert lockstep.wait(lambda: any(ns(m.clock) == 0 for m in lockstep.got["/clock"]))

    def test_reset_mid_push_ends_the_push_on_sim_push(self, lockstep: Probe) -> None:
        """/sim/reset while a push acts publishes its end sample (zero wrench, stamped at the
        reset time, frame_id the body) before resetting: exactly two /sim/push samples, and
        none later (the reset forgot the push)."""
        lockstep.reset()
        lockstep.step(10)
        push = ApplyPush.Request(body="torso", duration=5.0)
        push.force.x = 20.0
        assert lockstep.call("/sim/apply_push", push).accepted
        lockstep.step(40)
        assert lockstep.call("/sim/reset", Trigger.Request()).success
        assert lockstep.wait(lambda: len(lockstep.got["/sim/push"]) >= 2), "no end sample"
        lockstep.step(30)
        msgs = lockstep.got["/sim/push"]
        assert len(msgs) == 2, [(ns(m.header.stamp), m.wrench.force.x) for m in msgs]
        start, end = msgs
        assert ns(start.header.stamp) == 10 * DT_NS and start.wrench.force.x == 20.0
        assert ns(end.header.stamp) == 50 * DT_NS and end.header.frame_id == "torso"
        f, t = end.wrench.force, end.wrench.torque
        assert [f.x, f.y, f.z, t.x, t.y, t.z] == [0.0] * 6

    def test_step_requests_above_the_maximum_are_refused(self, lockstep: Probe) -> None:
        """/sim/step for more than max_step_request steps (the YAML default), or for
        2³² − 1, is refused: not successful, the message gives the maximum and the request,
        nothing is stepped or published; a request within the limit still steps."""
        from balance_estimators.nodes.common import load_defaults

        limit = int(load_defaults("sim_bridge", "sim_bridge.yaml")["max_step_request"])
        lockstep.reset()
        lockstep.step(3)
        for n in (limit + 1, 2**32 - 1):
            res = lockstep.call("/sim/step", StepSim.Request(steps=n))
            assert not res.success, res.message
            assert f"at most {limit} steps" in res.message and f"asked for {n}" in res.message
            assert res.step_count == 3 and res.sim_time == pytest.approx(3e-3, abs=1e-12)
        assert lockstep.step(7).step_count == 10
        assert lockstep.stamps("/joint_states") == [k * DT_NS for k in range(1, 11)]

    def test_keyframe_and_pacing_parameters_are_checked(self, lockstep: Probe) -> None:
        """Run-time parameter changes are cross-checked: an unknown keyframe or pacing is
        refused with the reason; keyframe "staggered" is accepted and /sim/reset then
        returns exactly to it."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        client = lockstep.node.create_client(SetParameters, "/sim_bridge/set_parameters")
        assert client.wait_for_service(timeout_sec=10.0)

        def set_param(name: str, value: str) -> Any:
            req = SetParameters.Request(
                parameters=[Parameter(name, value=value).to_parameter_msg()]
            )
            fut = client.call_async(req)
            assert lockstep.wait(fut.done)
            return fut.result().results[0]

        bad = set_param("keyframe", "handstand")
        assert not bad.successful and "staggered" in bad.reason
        bad = set_param("pacing", "warp")
        assert not bad.successful and "lockstep" in bad.reason
        assert set_param("keyframe", "staggered").successful
        try:
            lockstep.step(5)
            lockstep.reset()
            lockstep.step(2)
            sim = Simulation("biped", keyframe="staggered")
            sim.step(2)
            assert_state_equal(lockstep, 2, sim)
        finally:
            assert set_param("keyframe", "standing").successful
            lockstep.node.destroy_client(client)

    def test_pacing_can_change_at_run_time(self, lockstep: Probe) -> None:
        """Setting pacing to fast starts the clock on its own (step count grows without
        /sim/step); back to lockstep, it stops where it is and /sim/step works again."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        client = lockstep.node.create_client(SetParameters, "/sim_bridge/set_parameters")
        assert client.wait_for_service(timeout_sec=10.0)

        def set_pacing(value: str) -> None:
            msg = Parameter("pacing", value=value).to_parameter_msg()
            fut = client.call_async(SetParameters.Request(parameters=[msg]))
            assert lockstep.wait(fut.done) and fut.result().results[0].successful

        lockstep.reset()
        try:
            set_pacing("fast")
            assert lockstep.wait(lambda: int(_status(lockstep)["step_count"]) > 200)
        finally:
            set_pacing("lockstep")
        # The fast clock's chunk in flight may still land after the parameter service
        # answered (CI once read 2666 then 2692): stopped means the count settles.
        k = int(_status(lockstep)["step_count"])
        for _ in range(20):
            now = int(_status(lockstep)["step_count"])
            if now == k:
                break
            k = now
        assert int(_status(lockstep)["step_count"]) == k
        assert lockstep.call("/sim/step", StepSim.Request(steps=4)).step_count == k + 4
        lockstep.node.destroy_client(client)

    def test_status_reports_mode_and_time(self, lockstep: Probe) -> None:
        """/sim/status (DiagnosticStatus) reports sim time, step count, mode, paused, RTF."""
        lockstep.reset()
        lockstep.step(7)
        lockstep.got["/sim/status"].clear()
        assert lockstep.wait(lambda: bool(lockstep.got["/sim/status"]))
        st = lockstep.got["/sim/status"][-1]
        vals = {kv.key: kv.value for kv in st.values}
        assert vals["mode"] == "lockstep" and vals["paused"] == "false"
        assert vals["step_count"] == "7" and float(vals["sim_time"]) == pytest.approx(0.007)
        assert float(vals["real_time_factor"]) >= 0.0 and vals["model"] == "biped"


def test_encoder_bytes_are_the_messages() -> None:
    """The byte templates the node publishes deserialize to exactly the field-by-field
    messages, in double support, after a push, and in the air (no contact)."""
    sim = Simulation("biped")
    enc = StateEncoder(sim)
    sim.apply_push("torso", [0.0, 200.0, 0.0], [0.0, 0.0, 0.1], 0.1)
    for k in range(3):
        sim.step(40)
        if k == 2:
            sim.data.qpos[2] += 0.5  # lift: no contact
            sim.forward()
            assert not sim.contacts().any_contact
        t = sim.step_count * DT_NS + 123
        for b, m in zip(enc.encode(t), state_messages(sim, t), strict=True):
            assert deserialize_message(b, type(m)) == m


def test_every_yaml_parameter_has_a_spec() -> None:
    """Each key of config/sim_bridge.yaml has a ParamSpec (servo gains generated per key)."""
    from balance_estimators.nodes.common import load_defaults

    defaults = load_defaults("sim_bridge", "sim_bridge.yaml")
    names = {s.name for s in param_specs(defaults)}
    assert names == set(defaults) and {s.name for s in PARAMS} <= names


def _status(probe: Probe) -> dict[str, str]:
    """Values of the next /sim/status message."""
    probe.got["/sim/status"].clear()
    assert probe.wait(lambda: bool(probe.got["/sim/status"]))
    return {kv.key: kv.value for kv in probe.got["/sim/status"][-1].values}


@pytest.fixture(scope="class")
def running(ros: None) -> Iterator[Probe]:
    """A node in fast pacing; the probe listens to /clock, /sim/status, /sim/push only."""
    node = NodeProcess(pacing="fast", status_period=0.05)
    probe = Probe("probe_running", state_topics=False)
    yield probe
    probe.close()
    rc = node.close()
    assert rc == 0 and "Traceback" not in "".join(node.lines), "".join(node.lines)


@pytest.mark.usefixtures("ros")
class TestRunning:
    """A fast-paced node: pause stops time, /sim/step takes exactly N steps while paused."""

    def test_fast_mode_advances_and_reports(self, running: Probe) -> None:
        """Unpaused fast pacing advances sim time on its own (status step count grows,
        /clock follows) and /sim/step is refused while running."""
        a = int(_status(running)["step_count"])
        assert running.wait(lambda: int(_status(running)["step_count"]) > a + 100)
        st = _status(running)
        assert st["mode"] == "fast" and st["paused"] == "false"
        assert float(st["real_time_factor"]) > 0.0
        assert running.wait(lambda: bool(running.got["/clock"]))
        res = running.call("/sim/step", StepSim.Request(steps=5))
        assert not res.success and "pause" in res.message

    def test_pause_stops_time_and_step_takes_exactly_n(self, running: Probe) -> None:
        """Paused, the step count stays where /sim/pause left it (over several status
        periods); /sim/step N then moves it by exactly N; resuming runs on."""
        assert running.call("/sim/pause", SetBool.Request(data=True)).success
        k0 = int(_status(running)["step_count"])
        for _ in range(4):
            st = _status(running)
            assert int(st["step_count"]) == k0 and st["paused"] == "true"
        res = running.call("/sim/step", StepSim.Request(steps=37))
        assert res.success and res.step_count == k0 + 37
        assert res.sim_time == pytest.approx((k0 + 37) * 1e-3, abs=1e-12)
        assert int(_status(running)["step_count"]) == k0 + 37
        assert running.wait(lambda: ns(running.got["/clock"][-1].clock) == (k0 + 37) * DT_NS)
        # steps = 0: the current state again, time unchanged
        n_clock = len(running.got["/clock"])
        res = running.call("/sim/step", StepSim.Request(steps=0))
        assert res.success and res.step_count == k0 + 37
        assert running.wait(lambda: len(running.got["/clock"]) > n_clock)
        assert ns(running.got["/clock"][-1].clock) == (k0 + 37) * DT_NS
        assert running.call("/sim/pause", SetBool.Request(data=False)).success
        assert running.wait(lambda: int(_status(running)["step_count"]) > k0 + 137)


@pytest.fixture(scope="class")
def scripted(ros: None, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Probe]:
    """A lockstep node with a two-push script (push_script parameter)."""
    script = tmp_path_factory.mktemp("script") / "pushes.yaml"
    script.write_text(
        "pushes:\n"
        "  - {time: 0.05, body: torso, force: [0, 30, 0], point: [0.02, 0, 0.1], duration: 0.02}\n"
        "  - {time: 0.1, body: pelvis, force: [-20, 0, 0], duration: 0.01}\n"
    )
    node = NodeProcess(pacing="lockstep", push_script=str(script))
    probe = Probe("probe_scripted")
    probe.script = script  # type: ignore[attr-defined]
    yield probe
    probe.close()
    assert node.close() == 0


@pytest.mark.usefixtures("ros")
class TestPushScript:
    """Scripted pushes from the push_script parameter."""

    def test_scripted_pushes_are_applied_and_published(self, scripted: Probe) -> None:
        """Each script entry is published at its time (start sample: world force, frame_id
        = body, torque = (R p_body) × F; end sample: zero) and the trajectory equals the
        in-process simulation that loaded the same script, bit for bit."""
        scripted.reset()
        scripted.step(150)
        assert scripted.wait(lambda: len(scripted.got["/sim/push"]) >= 4)
        msgs = scripted.got["/sim/push"]
        assert [(ns(m.header.stamp), m.header.frame_id) for m in msgs] == [
            (50 * DT_NS, "torso"),
            (70 * DT_NS, "torso"),
            (100 * DT_NS, "pelvis"),
            (110 * DT_NS, "pelvis"),
        ]
        sim = ref_sim()
        sim.load_pushes(scripted.script)  # type: ignore[attr-defined]
        sim.step(50)
        R = sim.data.xmat[sim.model.body("torso").id].reshape(3, 3)
        tau = np.cross(R @ np.array([0.02, 0.0, 0.1]), [0.0, 30.0, 0.0])
        w = msgs[0].wrench
        assert [w.force.x, w.force.y, w.force.z] == [0.0, 30.0, 0.0]
        assert np.allclose([w.torque.x, w.torque.y, w.torque.z], tau, atol=1e-12)
        assert msgs[1].wrench.force.y == 0.0 and msgs[3].wrench.force.x == 0.0
        assert msgs[2].wrench.force.x == -20.0
        sim.step(100)
        assert_state_equal(scripted, 150, sim)


@pytest.mark.usefixtures("ros")
def test_steps_per_command_above_max_step_request_stops_start_up() -> None:
    """lockstep_steps_per_command above max_step_request is a configuration error at
    start-up: the node exits 2 with a message naming both parameters."""
    node = NodeProcess(pacing="lockstep", lockstep_steps_per_command=20000)
    try:
        rc = node.proc.wait(timeout=30)
    finally:
        node.close()  # a node that came up anyway must not outlive the test
    out = "".join(node.lines)
    assert rc == 2, out
    assert "lockstep_steps_per_command must be <= max_step_request (10000" in out
    assert "got 20000" in out and "Traceback" not in out


@pytest.mark.usefixtures("ros")
def test_realtime_start_has_no_catch_up_burst() -> None:
    """Realtime pacing starts its schedule at the first tick, so start-up (≈ 0.5 s here) is
    no backlog: the first /sim/status (5 s period) reports no lag from a catch-up burst
    (before: ≈ 0.4 s lag and WARN on every start)."""
    node = NodeProcess(pacing="realtime", status_period=5.0)
    try:
        probe = Probe("probe_realtime", state_topics=False)
        try:
            assert probe.wait(lambda: bool(probe.got["/sim/status"]), timeout=15.0)
            st = probe.got["/sim/status"][0]
            vals = {kv.key: kv.value for kv in st.values}
            assert int(vals["step_count"]) < 7500, vals  # the first status, not the second
            assert float(vals["lag"]) < 0.2, vals  # a stall of this loaded machine, at most
        finally:
            probe.close()
    finally:
        assert node.close() == 0


@pytest.mark.usefixtures("ros")
def test_stamps_and_sim_time_agree_for_a_timestep_off_the_ns_grid() -> None:
    """With a timestep that is not a whole number of ns (0.0012345678901 s), /clock and the
    state stamps are round(k·Δt·1e9) ns, the same instant as /sim/step's and /sim/status's
    sim_time k·Δt (before: k·round(Δt·1e9), 1 ns off by step 10 and drifting)."""
    dt = 0.0012345678901
    node = NodeProcess(pacing="lockstep", timestep=dt)
    try:
        probe = Probe("probe_timestep")
        try:
            res = probe.call("/sim/step", StepSim.Request(steps=10))
            assert res.success and res.sim_time == 10 * dt
            t10 = round(10 * dt * 1e9)
            assert probe.wait(
                lambda: (
                    bool(probe.got["/joint_states"])
                    and ns(probe.got["/joint_states"][-1].header.stamp) >= t10
                )
            )
            assert probe.stamps("/joint_states")[-10:] == [
                round(k * dt * 1e9) for k in range(1, 11)
            ]
            assert probe.wait(lambda: any(ns(m.clock) == t10 for m in probe.got["/clock"]))

            def status_time() -> str | None:  # the newest /sim/status after the step
                for st in reversed(probe.got["/sim/status"]):
                    vals = {kv.key: kv.value for kv in st.values}
                    if vals["step_count"] == "10":
                        return vals["sim_time"]
                return None

            assert probe.wait(lambda: status_time() is not None)
            assert status_time() == repr(10 * dt) == repr(res.sim_time)
        finally:
            probe.close()
    finally:
        assert node.close() == 0
