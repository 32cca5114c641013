"""Building typestore messages from plain data: defaults, conveniences, errors."""

from __future__ import annotations

import numpy as np
import pytest

from balance_estimators.bags.errors import BagError
from balance_estimators.bags.messages import build_message, message_to_dict, time_to_ns
from balance_estimators.bags.typestore import balance_typestore, message_definition
from balance_estimators.status import Status


def test_missing_fields_take_ros_defaults() -> None:
    """An empty mapping gives zeros, empty strings/sequences and an identity quaternion."""
    odom = build_message("nav_msgs/msg/Odometry", {})
    assert odom.header.frame_id == "" and odom.pose.pose.position.x == 0.0
    assert odom.pose.pose.orientation.w == 1.0 and odom.pose.covariance.shape == (36,)
    js = build_message("sensor_msgs/msg/JointState", {})
    assert js.name == [] and js.position.size == 0


def test_time_and_vector_conveniences() -> None:
    """Time fields accept nanoseconds; Point/Vector3 accept (x, y, z); Quaternion (x, y, z, w)."""
    msg = build_message(
        "geometry_msgs/msg/PoseStamped",
        {
            "header": {"stamp": 3_500_000_001},
            "pose": {"position": (1, 2, 3), "orientation": (0, 0, 1, 0)},
        },
    )
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (3, 500_000_001)
    assert time_to_ns(msg.header.stamp) == 3_500_000_001
    assert (msg.pose.position.z, msg.pose.orientation.z, msg.pose.orientation.w) == (3, 1, 0)


def test_unknown_field_is_named_with_the_known_ones() -> None:
    """A typo in a field name is a BagError listing the type's fields."""
    with pytest.raises(BagError, match=r"no field\(s\) \['stepneeded'\].*step_needed"):
        build_message("balance_msgs/msg/BalancePoint", {"stepneeded": True})


def test_wrong_value_kind_names_the_field_path() -> None:
    """A string where a number belongs names the full field path."""
    with pytest.raises(BagError, match=r"FootContacts\.feet\[0\]\.cop\.x"):
        build_message("balance_msgs/msg/FootContacts", {"feet": [{"cop": {"x": "far"}}]})


def test_status_constants_match_the_python_enum() -> None:
    """BalancePoint's STATUS_* constants (from the .msg file) equal balance_estimators.Status."""
    consts = {
        name: value
        for name, _, value in balance_typestore().fielddefs["balance_msgs/msg/BalancePoint"][0]
    }
    assert {f"STATUS_{s.name}": int(s) for s in Status} == consts


def test_round_trip_through_cdr_keeps_every_field() -> None:
    """build → serialize → deserialize → dict gives back the input values."""
    store = balance_typestore()
    data = {
        "name": "sfpe",
        "point": {"x": 0.1, "y": -0.2, "z": 0.0},
        "valid": True,
        "step_needed": True,
        "status": int(Status.NO_ROOT),
    }
    msg = build_message("balance_msgs/msg/BalancePoint", data)
    raw = store.serialize_cdr(msg, "balance_msgs/msg/BalancePoint")
    back = message_to_dict(store.deserialize_cdr(raw, "balance_msgs/msg/BalancePoint"))
    assert back == data


def test_definition_lists_each_dependency_once() -> None:
    """The concatenated schema of BalanceEstimate has every dependency exactly once."""
    text = message_definition("balance_msgs/msg/BalanceEstimate")
    for dep in ("balance_msgs/BalancePoint", "geometry_msgs/Polygon", "geometry_msgs/Point32"):
        assert text.count(f"\nMSG: {dep}\n") == 1
    assert text.count("\nMSG: geometry_msgs/Point\n") == 1
    assert np.char.startswith(text, "# Every balance point")
