"""The simulation's parameters, read from ``config/sim_bridge.yaml`` (ROS 2 parameter format).

The file has the shape ``sim_bridge: ros__parameters: {...}`` so the same file configures the
ROS node (``--params-file``) and the in-process :class:`sim_bridge.sim.Simulation`. Servo
gains are nested per model and joint group: ``servo.<model>.<group>.{kp, kd}`` (a joint uses
the longest group name its name contains; ``servo.default`` serves unknown models).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from balance_estimators.errors import ConfigError
from sim_bridge.servo import ServoGains

__all__ = [
    "DEFAULT_CONFIG",
    "SimConfig",
    "default_config_path",
    "load_config",
    "parse_parameters",
]

DEFAULT_CONFIG = Path(__file__).resolve().parents[1] / "config" / "sim_bridge.yaml"
"""The package's parameter file (source tree)."""

_PACKAGE = "balance_estimation"


def default_config_path() -> Path:
    """The parameter file: the source tree's, else ``share/balance_estimation/config`` of
    each prefix in ``AMENT_PREFIX_PATH`` (an installed package)."""
    if DEFAULT_CONFIG.is_file():
        return DEFAULT_CONFIG
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        candidate = Path(prefix) / "share" / _PACKAGE / "config" / "sim_bridge.yaml"
        if prefix and candidate.is_file():
            return candidate
    return DEFAULT_CONFIG


_PACINGS = ("lockstep", "fast", "realtime")


@dataclass(frozen=True)
class SimConfig:
    """Simulation parameters (SI units).

    Attributes:
        model: bundled model name (``biped``, ``humanoid``) or MJCF path.
        keyframe: keyframe to reset to (``""`` = the model's qpos0).
        timestep: physics step Δt, s (1e-4 … 1e-2).
        pacing: ``lockstep``, ``fast`` or ``realtime``.
        real_time_factor: simulated seconds per wall second under ``realtime`` pacing.
        viewer: open the MuJoCo viewer (only if a display exists).
        contact_threshold: minimum foot normal force for ``in_contact``, N.
        feet: foot body names, contacts are reported for these.
        push_script: push-script YAML file (``""`` = none).
        servo: gains per model name, per joint group.
    """

    model: str = "biped"
    keyframe: str = "standing"
    timestep: float = 0.001
    pacing: str = "realtime"
    real_time_factor: float = 1.0
    viewer: bool = False
    contact_threshold: float = 1.0
    feet: tuple[str, ...] = ("left_foot", "right_foot")
    push_script: str = ""
    servo: Mapping[str, Mapping[str, ServoGains]] = field(default_factory=dict)

    def gains_for(self, model_name: str) -> dict[str, ServoGains]:
        """Servo gain groups of ``model_name`` (else ``default``).

        Raises:
            ConfigError: neither ``servo.<model_name>`` nor ``servo.default`` exists.
        """
        groups = self.servo.get(model_name, self.servo.get("default"))
        if groups is None:
            raise ConfigError(
                f'no servo gains for model "{model_name}": expected servo.{model_name} or '
                f"servo.default in the parameters; have {sorted(self.servo)}"
            )
        return dict(groups)


def _number(params: Mapping[str, Any], key: str, default: float, lo: float, hi: float) -> float:
    v = params.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ConfigError(f"parameter {key} must be a finite number; got {v!r}")
    if not lo <= float(v) <= hi:
        raise ConfigError(f"parameter {key} must be in [{lo:g}, {hi:g}]; got {v}")
    return float(v)


def _gains(raw: Any) -> dict[str, dict[str, ServoGains]]:
    if not isinstance(raw, Mapping):
        raise ConfigError(
            f"parameter servo must be a mapping model -> group -> {{kp, kd}}; got {raw!r}"
        )
    out: dict[str, dict[str, ServoGains]] = {}
    for model, groups in raw.items():
        if not isinstance(groups, Mapping):
            raise ConfigError(f"servo.{model} must map joint groups to {{kp, kd}}")
        out[str(model)] = {}
        for group, g in groups.items():
            if not isinstance(g, Mapping) or set(g) != {"kp", "kd"}:
                raise ConfigError(
                    f"servo.{model}.{group} must be {{kp: N·m/rad, kd: N·m·s/rad}}; got {g!r}"
                )
            out[str(model)][str(group)] = ServoGains(float(g["kp"]), float(g["kd"]))
    return out


def load_config(path: str | Path | None = None) -> SimConfig:
    """Read the ``sim_bridge`` parameters from ``path`` (default: :func:`default_config_path`).

    Raises:
        ConfigError: missing file, not the ROS 2 parameter layout, or a value out of range.
    """
    p = Path(path) if path is not None else default_config_path()
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"cannot read simulation parameters {p}: {exc}") from None
    try:
        params = doc["sim_bridge"]["ros__parameters"]
    except (TypeError, KeyError):
        raise ConfigError(f"{p} must have the layout 'sim_bridge: ros__parameters: ...'") from None
    if not isinstance(params, Mapping):
        raise ConfigError(f"{p}: sim_bridge.ros__parameters must be a mapping")
    return parse_parameters(params)


def parse_parameters(params: Mapping[str, Any]) -> SimConfig:
    """Build a :class:`SimConfig` from the ``ros__parameters`` mapping (nested ``servo``).

    The ROS node calls this with its declared parameter values (``servo.<model>.<group>.kp``
    regrouped into nested mappings); keys the simulation does not use (e.g. the node's
    ``publish_every``) are ignored.

    Raises:
        ConfigError: a value out of range or malformed.
    """
    pacing = str(params.get("pacing", "realtime"))
    if pacing not in _PACINGS:
        raise ConfigError(f"parameter pacing must be one of {_PACINGS}; got {pacing!r}")
    feet = params.get("feet", ["left_foot", "right_foot"])
    if not isinstance(feet, list | tuple) or not all(isinstance(f, str) for f in feet):
        raise ConfigError(f"parameter feet must be a list of body names; got {feet!r}")
    return SimConfig(
        model=str(params.get("model", "biped")),
        keyframe=str(params.get("keyframe", "standing")),
        timestep=_number(params, "timestep", 0.001, 1e-4, 1e-2),
        pacing=pacing,
        real_time_factor=_number(params, "real_time_factor", 1.0, 1e-3, 1e3),
        viewer=bool(params.get("viewer", False)),
        contact_threshold=_number(params, "contact_threshold", 1.0, 0.0, 1e4),
        feet=tuple(feet),
        push_script=str(params.get("push_script", "")),
        servo=_gains(params.get("servo", {})),
    )
