"""The Foxglove layout refers only to topics and fields the recorded bags really have."""

from __future__ import annotations

import json
import re
from pathlib import Path

from rosbags.typesys.base import Nodetype

from balance_estimators.bags.recorder import TOPIC_TYPES
from balance_estimators.bags.typestore import balance_typestore
from balance_estimators.suite import ESTIMATORS

LAYOUT = Path(__file__).resolve().parents[2] / "config" / "foxglove_layout.json"


def _resolves(msgtype: str, path: str) -> bool:
    """Whether a dotted message path (with [i] indices) names a field of msgtype."""
    store = balance_typestore()
    current = msgtype
    for part in path.split("."):
        name = re.sub(r"\[\d+\]$", "", part)
        fields = dict(store.fielddefs[current][1])
        if name not in fields:
            return False
        nodetype, detail = fields[name]
        if nodetype == Nodetype.NAME:
            current = detail
        elif nodetype in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            (elem_type, elem_detail), _ = detail
            if elem_type == Nodetype.NAME:
                current = elem_detail
    return True


def _paths() -> list[str]:
    layout = json.loads(LAYOUT.read_text())
    out = []
    for panel, config in layout["configById"].items():
        for entry in config.get("paths", []):
            out.append(entry["value"])
        if panel.startswith("RawMessages"):
            out.append(config["topicPath"])
    return out


def test_every_plotted_path_is_a_field_of_its_topic_type() -> None:
    """Plot/StateTransitions/RawMessages paths: known topic + existing field chain."""
    paths = _paths()
    assert paths
    for value in paths:
        topic, _, field = value.partition(".")
        assert topic in TOPIC_TYPES, value
        assert not field or _resolves(TOPIC_TYPES[topic], field), value


def test_plots_show_x_and_y_of_all_six_balance_points() -> None:
    """The two Plot panels plot /balance/estimate.<point>.point.{x,y} for every estimator."""
    paths = set(_paths())
    for name in ESTIMATORS:
        for axis in "xy":
            assert f"/balance/estimate.{name}.point.{axis}" in paths


def test_3d_panel_shows_markers_in_the_world_frame() -> None:
    """The 3D panel follows the 'world' frame and shows /balance/markers."""
    layout = json.loads(LAYOUT.read_text())
    (scene,) = [c for k, c in layout["configById"].items() if k.startswith("3D!")]
    assert scene["followTf"] == "world"
    assert scene["topics"]["/balance/markers"]["visible"] is True
    panels = json.dumps(layout["layout"])
    assert all(panel in panels for panel in layout["configById"])
