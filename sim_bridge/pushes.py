"""External pushes: validation, scheduling on the step grid, application via ``xfrc_applied``.

A push is a constant world-frame force F (N) applied at a point p_b fixed in a body (body
frame, m) for a duration T (s). MuJoCo's ``xfrc_applied`` acts at the body's centre of mass,
so the point offset becomes a torque:

    xfrc_applied[body] = (τ, F),   τ = (p_w − c) × F,   p_w = x_body + R_body p_b      [N·m, N]

with x_body, R_body the body frame and c its COM, all taken from the kinematics of the state
the step starts from (``mj_step1`` runs first whenever a push is active, so the lever arm is
exact, not one step old). Pushes live on the step grid: a push accepted at time t_0 covers
steps k_0 … k_0 + n − 1 with k_0 = ⌈t_0/Δt⌉ and n = round(T/Δt) ≥ 1, so its impulse is
exactly F·n·Δt. The recorded duration is n·Δt.

Push scripts (YAML) are a list under ``pushes``::

    pushes:
      - {time: 1.0, body: torso, force: [0, 50, 0], point: [0, 0, 0], duration: 0.1}
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import ConfigError, SimError

__all__ = [
    "MAX_PUSH_DURATION",
    "MAX_PUSH_FORCE",
    "MAX_PUSH_OFFSET",
    "PushRecord",
    "PushScheduler",
    "ScriptedPush",
    "load_push_script",
    "parse_push_script",
]

FloatArray = NDArray[np.float64]

MAX_PUSH_FORCE = 10_000.0
"""Largest accepted push force magnitude, N."""
MAX_PUSH_DURATION = 10.0
"""Longest accepted push, s."""
MAX_PUSH_OFFSET = 1.0
"""Largest accepted distance of the application point from the body origin, m.

1 m covers every point on or near a body of the bundled models (the humanoid is 1.5 m tall
and its longest links are < 0.5 m) with room to spare; a longer lever arm only turns a force
into a huge torque on a light body (10 kN at 5 m on a 1 kg foot made MuJoCo unstable)."""


@dataclass(frozen=True)
class PushRecord:
    """One accepted push, as applied (ground truth for recordings).

    Attributes:
        start_time: simulation time of the first pushed step, s.
        body: pushed body name.
        force: force, N, world frame (constant over the push).
        point: application point, m, body frame.
        duration: n·Δt, s (the requested duration rounded to whole steps).
        start_step: index of the first pushed step.
        num_steps: number of pushed steps n.
        source: ``"api"`` or ``"script"``.
    """

    start_time: float
    body: str
    force: tuple[float, float, float]
    point: tuple[float, float, float]
    duration: float
    start_step: int
    num_steps: int
    source: str = "api"

    @property
    def impulse(self) -> FloatArray:
        """Linear impulse F·duration, N·s, world frame."""
        return np.asarray(self.force) * self.duration


@dataclass(frozen=True)
class ScriptedPush:
    """One entry of a push script: like :meth:`PushScheduler.schedule` arguments, time in s."""

    time: float
    body: str
    force: tuple[float, float, float]
    point: tuple[float, float, float]
    duration: float


def _vec3(x: ArrayLike, what: str, limit: float, unit: str) -> tuple[float, float, float]:
    try:
        a = np.asarray(x, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise SimError(f"{what} must be 3 numbers ({unit}); got {x!r}") from None
    if a.shape[0] != 3:
        raise SimError(f"{what} must be 3 numbers ({unit}); got {a.shape[0]}")
    if not np.all(np.isfinite(a)):
        raise SimError(f"{what} must be finite; got {a.tolist()}")
    norm = float(np.linalg.norm(a))
    if norm > limit:
        raise SimError(f"{what} magnitude must be <= {limit:g} {unit}; got {norm:.6g} {unit}")
    return (float(a[0]), float(a[1]), float(a[2]))


class PushScheduler:
    """Validates, schedules and applies pushes on one MuJoCo model.

    Args:
        model: the MuJoCo model (its timestep defines the step grid).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self._dt = float(model.opt.timestep)
        self._bodies = {model.body(i).name: i for i in range(1, model.nbody)}
        self.records: list[PushRecord] = []
        self._pending: list[tuple[PushRecord, int]] = []  # (record, body id), by start step
        self._active: list[tuple[PushRecord, int]] = []
        self.next_event: int = 2**62  # step index of the next start or end, else "never"
        self._dirty = False
        self.idle_until: int = 2**62
        self.applied_bodies: frozenset[int] = frozenset()  # bodies pushed in the last step

    @property
    def body_names(self) -> tuple[str, ...]:
        """Bodies that can be pushed (every body except the world)."""
        return tuple(self._bodies)

    def clear(self) -> None:
        """Forget all pushes (pending, active and recorded)."""
        self.records.clear()
        self._pending.clear()
        self._active.clear()
        self.next_event = 2**62
        self._dirty = True
        self.applied_bodies = frozenset()
        self._refresh_idle()

    def schedule(
        self,
        body: str,
        force_world: ArrayLike,
        point_body: ArrayLike,
        duration: float,
        start_step: int,
        source: str = "api",
    ) -> PushRecord:
        """Validate and schedule a push starting at step ``start_step``.

        Raises:
            SimError: unknown body; force not 3 finite numbers or > MAX_PUSH_FORCE N; point
                not 3 finite numbers or farther than MAX_PUSH_OFFSET m; duration not finite,
                not > 0, > MAX_PUSH_DURATION s, or shorter than half a timestep.
        """
        if not isinstance(body, str) or body not in self._bodies:
            raise SimError(
                f'cannot push body "{body}": not in the model; bodies: {list(self._bodies)}'
            )
        force = _vec3(force_world, "push force (world frame)", MAX_PUSH_FORCE, "N")
        point = _vec3(point_body, "push point (body frame)", MAX_PUSH_OFFSET, "m")
        try:
            T = float(duration)
        except (TypeError, ValueError):
            raise SimError(f"push duration must be a number of seconds; got {duration!r}") from None
        if not math.isfinite(T) or T <= 0.0 or T > MAX_PUSH_DURATION:
            raise SimError(
                f"push duration must be finite, > 0 and <= {MAX_PUSH_DURATION:g} s; got {T!r}"
            )
        n = round(T / self._dt)
        if n < 1:
            raise SimError(
                f"push duration {T:g} s is shorter than half a timestep ({self._dt:g} s)"
            )
        rec = PushRecord(
            start_time=start_step * self._dt,
            body=body,
            force=force,
            point=point,
            duration=n * self._dt,
            start_step=int(start_step),
            num_steps=int(n),
            source=source,
        )
        self.records.append(rec)
        self._pending.append((rec, self._bodies[body]))
        self._pending.sort(key=lambda e: e[0].start_step)
        self._update_next_event()
        return rec

    def _update_next_event(self) -> None:
        events = [r.start_step for r, _ in self._pending[:1]]
        events += [r.start_step + r.num_steps for r, _ in self._active]
        self.next_event = min(events) if events else 2**62
        self._refresh_idle()

    def _refresh_idle(self) -> None:
        # steps before idle_until need no push work at all (nothing active, nothing to clear)
        self.idle_until = -1 if (self._active or self._dirty) else self.next_event

    @property
    def active(self) -> bool:
        """Whether some push acts on the coming step (after :meth:`update`)."""
        return bool(self._active)

    def update(self, step: int) -> None:
        """Start and end pushes so that exactly those covering ``step`` are active."""
        while self._pending and self._pending[0][0].start_step <= step:
            self._active.append(self._pending.pop(0))
        self._active = [(r, b) for r, b in self._active if step < r.start_step + r.num_steps]
        self._dirty = True
        self._update_next_event()

    def apply(self, data: mujoco.MjData) -> None:
        """Write ``xfrc_applied`` for the active pushes from the current kinematics.

        Call after ``mj_step1`` (or any kinematics pass) of the state the step starts from.
        """
        if not self._dirty and not self._active:
            return
        data.xfrc_applied[:] = 0.0
        self.applied_bodies = frozenset(b for _, b in self._active)
        for rec, b in self._active:
            F = np.asarray(rec.force)
            p_w = data.xpos[b] + data.xmat[b].reshape(3, 3) @ np.asarray(rec.point)
            data.xfrc_applied[b, :3] += F
            data.xfrc_applied[b, 3:] += np.cross(p_w - data.xipos[b], F)
        self._dirty = bool(self._active)
        self._refresh_idle()


def parse_push_script(entries: Sequence[Mapping[str, Any]]) -> list[ScriptedPush]:
    """Parse push-script entries ``{time, body, force, point?, duration}`` (point defaults to 0).

    Raises:
        ConfigError: a missing or malformed field (the message names the entry index).
    """
    out = []
    for i, e in enumerate(entries):
        if not isinstance(e, Mapping):
            raise ConfigError(f"push script entry {i} must be a mapping; got {e!r}")
        unknown = set(e) - {"time", "body", "force", "point", "duration"}
        missing = {"time", "body", "force", "duration"} - set(e)
        if unknown or missing:
            raise ConfigError(
                f"push script entry {i}: expected keys time, body, force, duration (point "
                f"optional); missing {sorted(missing)}, unknown {sorted(unknown)}"
            )
        try:
            force = tuple(float(v) for v in e["force"])
            point = tuple(float(v) for v in e.get("point", (0.0, 0.0, 0.0)))
            t, T = float(e["time"]), float(e["duration"])
        except (TypeError, ValueError):
            raise ConfigError(f"push script entry {i}: non-numeric field in {dict(e)}") from None
        if len(force) != 3 or len(point) != 3:
            raise ConfigError(f"push script entry {i}: force and point need 3 numbers each")
        if not math.isfinite(t) or t < 0.0:
            raise ConfigError(f"push script entry {i}: time must be finite and >= 0; got {t}")
        out.append(ScriptedPush(t, str(e["body"]), force, point, T))
    return sorted(out, key=lambda p: p.time)


def load_push_script(path: str | Path) -> list[ScriptedPush]:
    """Read a push-script YAML file (see the module docstring for the format).

    Raises:
        ConfigError: the file is missing, not YAML, or has no ``pushes`` list.
    """
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"cannot read push script {p}: {exc}") from None
    if not isinstance(doc, Mapping) or not isinstance(doc.get("pushes"), list):
        raise ConfigError(f"push script {p} must be a mapping with a list under 'pushes'")
    return parse_push_script(doc["pushes"])
