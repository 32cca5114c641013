"""MuJoCo simulation of the bundled bipeds: models, an in-process lockstep API, a ROS 2 node.

In-process use (no ROS)::

    from sim_bridge import Simulation

    sim = Simulation("biped", keyframe="standing")      # 1 kHz, servos hold the keyframe
    sim.apply_push("torso", force_world=[0, 50, 0], point_body=[0, 0, 0], duration=0.1)
    sim.step(1000)                                       # lockstep: returns when done
    s = sim.state()                                      # time, base, joints, contacts
    s.contacts.cop, s.base.linear_velocity, s.joints.positions

Modules: :mod:`sim_bridge.sim` (Simulation, BaseState, JointStates, Pacing),
:mod:`sim_bridge.contacts` (per-foot wrench and COP), :mod:`sim_bridge.servo` (PD law),
:mod:`sim_bridge.pushes` (push validation, scheduling, scripts), :mod:`sim_bridge.config`
(``config/sim_bridge.yaml``), :mod:`sim_bridge.keyframes` (keyframe solver for the models).
"""

from balance_estimators._setup import require_setup

require_setup("sim_bridge", ("numpy", "yaml", "mujoco"))

from sim_bridge.config import SimConfig, load_config
from sim_bridge.contacts import ContactExtractor, Contacts, FootContact
from sim_bridge.pushes import PushRecord, ScriptedPush, load_push_script, parse_push_script
from sim_bridge.servo import JointCommand, ServoGains
from sim_bridge.sim import (
    MODELS_DIR,
    BaseState,
    JointStates,
    Pacing,
    RunStats,
    SimState,
    Simulation,
    resolve_model,
)

__all__ = [
    "MODELS_DIR",
    "BaseState",
    "ContactExtractor",
    "Contacts",
    "FootContact",
    "JointCommand",
    "JointStates",
    "Pacing",
    "PushRecord",
    "RunStats",
    "ScriptedPush",
    "ServoGains",
    "SimConfig",
    "SimState",
    "Simulation",
    "load_config",
    "load_push_script",
    "parse_push_script",
    "resolve_model",
]
