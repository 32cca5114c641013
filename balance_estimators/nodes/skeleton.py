"""A node that comes up, declares and logs its parameters, and spins.

Used by the executables whose full behaviour has not landed yet, so every executable of the
design exists and starts cleanly from day one.
"""

from __future__ import annotations

from collections.abc import Sequence

from balance_estimators.nodes.common import (
    ParamSpec,
    declare_parameters,
    load_defaults,
    require_ros,
    run_node,
)

__all__ = ["run_skeleton"]


def run_skeleton(
    exe: str, node_name: str, yaml_file: str, specs: Sequence[ParamSpec], purpose: str
) -> int:
    """Run ``node_name`` with parameters from ``config/<yaml_file>``; log them and spin."""

    require_ros(exe)
    from rclpy.node import Node

    def make() -> Node:
        node = Node(node_name)
        values = declare_parameters(
            node, specs, load_defaults(node_name, yaml_file), allow_extra=True
        )
        log = node.get_logger()
        log.info(f"{node_name} up: {purpose}")
        for key, value in values.items():
            log.info(f"  {key} = {value!r}")
        return node

    return run_node(exe, make)
