"""Record a running :class:`sim_bridge.sim.Simulation` into a bag, without DDS.

:class:`SimBagRecorder` is a ``Simulation.run`` callback: every call records the state
topics (``/clock``, ``/joint_states``, ``/base_odom``, ``/foot_contacts``) and, at lower
rates, the estimator suite's result (``/balance/estimate``, ``/balance/markers``); pushes
accepted by the simulation are recorded on ``/sim/push`` as they appear. A gait runner
adds ``/gait/targets`` through :meth:`SimBagRecorder.record_targets`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from balance_estimators._closing import Closing
from balance_estimators.bags.convert import (
    record_estimate,
    record_gait_targets,
    record_push,
    record_sim_state,
    run_targets_messages,
    stamp_ns,
)
from balance_estimators.bags.recorder import TOPIC_TYPES, BagRecorder, MessageSink, OrderedBuffer
from balance_estimators.robot import mujoco_to_pinocchio

if TYPE_CHECKING:
    from balance_estimators.gait.runner import RunResult
    from balance_estimators.gait.targets import GaitTargets
    from balance_estimators.suite import BalanceEstimateResult, BalanceEstimator
    from sim_bridge.sim import Simulation

__all__ = ["RecordingSimulation", "SimBagRecorder"]


class SimBagRecorder(Closing):
    """A ``Simulation.run`` callback that records the simulation into a new bag.

    Args:
        path: bag directory to create.
        sim: the simulation (its model name goes into ``custom_data.robot_model``).
        estimator: the suite to evaluate for ``/balance/estimate`` (None: not recorded).
        estimate_every: record an estimate every this many callbacks.
        markers_every: record ``/balance/markers`` every this many estimates (0: never).
        custom_data: extra ``metadata.yaml`` custom data.
        ordered: buffer every message and write them sorted by stamp on :meth:`close`
            (for producers that add messages late, e.g. :meth:`record_run_targets`).
    """

    def __init__(
        self,
        path: str | Path,
        sim: Simulation,
        estimator: BalanceEstimator | None = None,
        *,
        estimate_every: int = 1,
        markers_every: int = 4,
        custom_data: dict[str, str] | None = None,
        ordered: bool = False,
    ) -> None:
        data = {"robot_model": sim.name, "timestep": repr(sim.timestep)}
        data.update(custom_data or {})
        self.recorder = BagRecorder(path, custom_data=data)
        self._buffer = OrderedBuffer() if ordered else None
        self.sink: MessageSink = self._buffer if self._buffer is not None else self.recorder
        self.estimator = estimator
        self.estimate_every = max(1, estimate_every)
        self.markers_every = markers_every
        self._calls = 0
        self._estimates = 0
        self._pushes_seen = 0
        self.last_estimate: BalanceEstimateResult | None = None

    def estimate(self, sim: Simulation) -> BalanceEstimateResult:
        """The suite's result for the current simulation state (measured COP when in contact)."""
        assert self.estimator is not None
        state = mujoco_to_pinocchio(self.estimator.robot, sim.data.qpos, sim.data.qvel)
        contacts = sim.contacts()
        flags = tuple(bool(c) for c in contacts.in_contact)
        cop = contacts.cop if contacts.any_contact else None
        return self.estimator.estimate(state.q, state.v, flags, cop)

    def __call__(self, sim: Simulation) -> None:
        """Record the current state (and, on schedule, an estimate and markers)."""
        pushes = sim.pushes
        for push in pushes[self._pushes_seen :]:
            record_push(self.sink, push)
        self._pushes_seen = len(pushes)
        stamp = record_sim_state(self.sink, sim.state())
        if self.estimator is not None and self._calls % self.estimate_every == 0:
            result = self.estimate(sim)
            self.last_estimate = result
            markers = self.markers_every > 0 and self._estimates % self.markers_every == 0
            record_estimate(self.sink, result, stamp, markers=markers)
            self._estimates += 1
        self._calls += 1

    def rearm(self) -> None:
        """Forget the pushes seen so far (after a simulation reset)."""
        self._pushes_seen = 0

    def record_targets(self, targets: GaitTargets) -> None:
        """Record the gait's targets of this tick on ``/gait/targets``."""
        record_gait_targets(self.sink, targets, stamp_ns(targets.time))

    def record_run_targets(self, result: RunResult) -> None:
        """Record ``/gait/targets`` of a finished gait run (see ``run_targets_messages``)."""
        for stamp, msg in run_targets_messages(result):
            self.sink.write("/gait/targets", TOPIC_TYPES["/gait/targets"], stamp, msg)

    def close(self) -> None:
        """Write buffered messages (when ``ordered``) and finish the bag."""
        if self._buffer is not None:
            self._buffer.flush(self.recorder)
        self.recorder.close()


class RecordingSimulation:
    """A stand-in for a ``Simulation`` that records it every ``every`` physics steps.

    For code that drives the simulation itself through ``step(n)`` (such as
    ``balance_estimators.gait.runner.run``): every attribute is forwarded to the wrapped
    simulation, and ``step(n)`` steps in chunks of ``every``, calling ``recorder`` after each
    chunk. ``reset`` re-arms the push bookkeeping of the recorder.

    Args:
        sim: the simulation to drive.
        recorder: called with the simulation after every ``every`` steps.
        every: physics steps between recordings.
    """

    def __init__(self, sim: Simulation, recorder: SimBagRecorder, every: int = 1) -> None:
        self._sim = sim
        self._recorder = recorder
        self._every = max(1, int(every))
        self._pending = 0

    def __getattr__(self, name: str) -> Any:
        """Forward everything else to the simulation."""
        return getattr(self._sim, name)

    def reset(self, keyframe: str | None = None) -> None:
        """Reset the simulation (pushes are forgotten, so the recorder's count restarts)."""
        self._sim.reset(keyframe)
        self._recorder.rearm()
        self._pending = 0

    def step(self, n: int = 1) -> None:
        """Advance ``n`` steps, recording after every ``every`` of them."""
        left = int(n)
        while left > 0:
            k = min(left, self._every - self._pending)
            self._sim.step(k)
            left -= k
            self._pending += k
            if self._pending == self._every:
                self._pending = 0
                self._recorder(self._sim)
