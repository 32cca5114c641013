"""A recorded in-process closed loop (sim + estimator + BalanceController) for the gait node tests.

`push_recovery_ticks()` runs the bundled biped in lockstep, as ``gait/runner.py`` does, with a
push from behind large enough for a recovery step, and keeps every control tick: the sim
state (what the sim bridge would publish), the ground-truth estimate, and the library's
targets and servo command. The node tests replay the ticks over DDS and compare the nodes'
answers with the library's. `publish_state` sends one tick's robot state as the sim bridge
does (odometry, contacts, then the joint state).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
GAIT_YAML = ROOT / "config" / "gait.yaml"
TRACKING_YAML = ROOT / "config" / "tracking.yaml"
CONTROL_STEPS = 5  # physics steps (1 ms) per control tick: the IK's dt of config/tracking.yaml


@dataclass(frozen=True)
class Tick:
    """One control tick of the recorded run (stamp in ns, sim time)."""

    stamp: int
    state: Any  # sim_bridge SimState (joints, base, contacts)
    estimate: Any  # suite BalanceEstimateResult of the ground truth
    targets: Any  # GaitTargets of the library's state machine
    command: Any  # ControlCommand of BalanceController (the tracker's output)


@cache
def push_recovery_ticks(
    n_ticks: int = 200, force: float = 120.0, push_time: float = 0.2
) -> tuple[Tick, ...]:
    """Ticks of the biped pushed from behind (force N for 0.1 s at the torso), 5 ms apart."""
    from balance_estimators.control.whole_body_ik import IkParameters
    from balance_estimators.gait.controller import BalanceController, FootContactSample
    from balance_estimators.gait.feet import Foot
    from balance_estimators.gait.state_machine import (
        FootGeometry,
        GaitParameters,
        ReferenceSample,
    )
    from balance_estimators.robot import load_robot, mujoco_to_pinocchio
    from balance_estimators.suite import BalanceEstimator, EstimatorConfig
    from balance_estimators.support_polygon import sole_points_from_mjcf
    from sim_bridge import Simulation

    sim = Simulation("biped", keyframe="standing", viewer=False)
    robot = load_robot(sim.path)
    suite = BalanceEstimator(robot, EstimatorConfig(angular_momentum="measured"))
    geometry = [
        FootGeometry(np.asarray(sole_points_from_mjcf(sim.path, b), dtype=float))
        for b in ("left_foot", "right_foot")
    ]
    controller = BalanceController(
        robot,
        *geometry,
        GaitParameters.from_yaml(GAIT_YAML),
        IkParameters.from_yaml(TRACKING_YAML),
    )
    sim.apply_push("torso", (force, 0.0, 0.0), (0.0, 0.0, 0.0), 0.1, start_time=push_time)
    ticks = []
    for _ in range(n_ticks):
        stamp = sim.step_count * 1_000_000
        st = mujoco_to_pinocchio(robot, sim.data.qpos, sim.data.qvel)
        contacts = sim.contacts()
        lf, rf = contacts.foot("left_foot"), contacts.foot("right_foot")
        samples = {
            Foot.LEFT: FootContactSample(lf.in_contact, lf.normal_force, lf.cop),
            Foot.RIGHT: FootContactSample(rf.in_contact, rf.normal_force, rf.cop),
        }
        cop = contacts.cop if contacts.any_contact else None
        est = suite.estimate(st.q, st.v, (lf.in_contact, rf.in_contact), cop)
        estimates = {
            n: ReferenceSample(
                np.asarray(getattr(est, n).point, dtype=float),
                bool(getattr(est, n).valid),
                bool(getattr(est, n).step_needed),
            )
            for n in ("icp", "dcm", "fpe3d", "gfpe", "sfpe")
        }
        cmd = controller.step(stamp * 1e-9, st.q, st.v, samples, cop, estimates)
        ticks.append(Tick(stamp, sim.state(), est, cmd.targets, cmd))
        sim.set_command(cmd.positions, cmd.joint_names, cmd.velocities, cmd.efforts)
        sim.step(CONTROL_STEPS)
    return tuple(ticks)


def publish_state(pubs: dict[str, Any], state: Any, stamp: int) -> None:
    """Publish a sim state's /base_odom, /foot_contacts and /joint_states stamped ``stamp``."""
    from balance_msgs.msg import FootContacts
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from balance_estimators.bags.convert import foot_contacts_msg, joint_state_msg, odometry_msg
    from balance_estimators.nodes.rosmsg import to_ros

    pubs["odom"].publish(to_ros(Odometry, odometry_msg(state.base, stamp)))
    pubs["contacts"].publish(to_ros(FootContacts, foot_contacts_msg(state.contacts, stamp)))
    pubs["joints"].publish(to_ros(JointState, joint_state_msg(state.joints, stamp)))


def diag_values(diag: Any) -> dict[str, str]:
    """Key → value of every status of a diagnostic_msgs/DiagnosticArray."""
    return {kv.key: kv.value for st in diag.status for kv in st.values}
