"""MCAP bags in rosbag2's layout: typestore, writer, in-process recorder, reader, analysis.

No rclpy here: a ROS recorder node forwards serialized CDR into :class:`BagRecorder`
(``write_raw``), a replay node publishes what :class:`BagReplay` hands it, and the offline
analysis (``balance-analyze``, :mod:`balance_estimators.bags.analyze`) needs no ROS at all.
"""

from balance_estimators._setup import require_setup

require_setup("balance-analyze")

from balance_estimators.bags.errors import (
    BagError,
    BagFormatError,
    MissingTopicError,
    UnknownSchemaError,
)
from balance_estimators.bags.messages import build_message, message_to_dict
from balance_estimators.bags.reader import BagMessage, BagReader, BagTopic
from balance_estimators.bags.recorder import TOPIC_TYPES, BagRecorder, OrderedBuffer
from balance_estimators.bags.replay import BagReplay, ReplayItem, ReplayStats
from balance_estimators.bags.typestore import balance_typestore, message_definition, type_hash
from balance_estimators.bags.writer import BagWriter

__all__ = [
    "TOPIC_TYPES",
    "BagError",
    "BagFormatError",
    "BagMessage",
    "BagReader",
    "BagRecorder",
    "BagReplay",
    "BagTopic",
    "BagWriter",
    "MissingTopicError",
    "OrderedBuffer",
    "ReplayItem",
    "ReplayStats",
    "UnknownSchemaError",
    "balance_typestore",
    "build_message",
    "message_definition",
    "message_to_dict",
    "type_hash",
]
