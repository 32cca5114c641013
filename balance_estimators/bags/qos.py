"""Offered QoS profiles stored per topic, serialized as rosbag2 Jazzy does (metadata v9).

rosbag2 records the QoS each publisher offered so ``ros2 bag play`` can offer the same.
Metadata version 9 (Jazzy) writes the policies by name (``keep_last``, ``best_effort``…):
as a YAML list in ``metadata.yaml`` and as a YAML string in the MCAP channel's
``offered_qos_profiles`` metadata entry. Unset durations are ROS's "infinite"
(``RMW_DURATION_INFINITE`` = 9223372036 s 854775807 ns), as discovery reports them.

Profiles follow the design's conventions: sensor streams use the sensor-data profile
(best effort, keep last 5), estimates and targets are reliable (keep last 10), ``/clock``
is best effort with depth 1 (rclcpp's ``ClockQoS``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import yaml
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2.metadata import dump_qos_v9

__all__ = [
    "CLOCK_QOS",
    "DEFAULT_TOPIC_QOS",
    "RELIABLE_QOS",
    "SENSOR_DATA_QOS",
    "make_qos",
    "qos_for_topic",
    "qos_metadata_list",
    "qos_metadata_string",
]

_INFINITE = QosTime(9223372036, 854775807)


def make_qos(
    *,
    depth: int,
    reliable: bool,
    transient_local: bool = False,
) -> Qos:
    """A keep-last QoS profile with ROS's default (infinite) deadline/lifespan/lease."""
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=depth,
        reliability=QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
        durability=QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
        deadline=_INFINITE,
        lifespan=_INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=_INFINITE,
        avoid_ros_namespace_conventions=False,
    )


SENSOR_DATA_QOS = make_qos(depth=5, reliable=False)
RELIABLE_QOS = make_qos(depth=10, reliable=True)
CLOCK_QOS = make_qos(depth=1, reliable=False)

DEFAULT_TOPIC_QOS: dict[str, Qos] = {
    "/joint_states": SENSOR_DATA_QOS,
    "/base_odom": SENSOR_DATA_QOS,
    "/foot_contacts": SENSOR_DATA_QOS,
    "/clock": CLOCK_QOS,
    "/sim/push": RELIABLE_QOS,
    "/balance/estimate": RELIABLE_QOS,
    "/balance/estimate_walking": RELIABLE_QOS,
    "/balance/markers": RELIABLE_QOS,
    "/gait/targets": RELIABLE_QOS,
}


def qos_for_topic(topic: str) -> Qos:
    """The project's offered profile for ``topic`` (reliable, depth 10, if not listed)."""
    return DEFAULT_TOPIC_QOS.get(topic, RELIABLE_QOS)


def qos_metadata_list(profiles: Sequence[Qos]) -> list[dict[str, Any]]:
    """Profiles as the v9 ``metadata.yaml`` list (policy names in lower case)."""
    return [dict(item) for item in dump_qos_v9(list(profiles))]


def qos_metadata_string(profiles: Sequence[Qos]) -> str:
    """Profiles as the YAML string stored in the MCAP channel metadata (empty if none)."""
    if not profiles:
        return ""
    return yaml.safe_dump(qos_metadata_list(profiles), sort_keys=False, default_flow_style=False)
