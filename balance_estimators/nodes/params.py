"""ROS parameters derived from a library parameter dataclass, and node-only YAML sections.

`dataclass_specs` turns the fields of a frozen parameter dataclass (``GaitParameters``,
``IkParameters``) into :class:`~balance_estimators.nodes.common.ParamSpec` entries whose
descriptions come from the class docstring's ``Attributes:`` section, so a field the library
adds needs no node change (only its YAML default).

Node-only keys live in the same parameter file, in a second section for the same node,
``/**/<node>:`` (rcl's wildcard: the node in any namespace). The library's own ``from_yaml``
readers take only the ``<node>:`` section and reject unknown keys, so they never see these.
`load_node_defaults` merges both sections.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterable, Mapping
from typing import Any

from balance_estimators.errors import ConfigError
from balance_estimators.nodes.common import ParamSpec, load_defaults

__all__ = ["attribute_docs", "dataclass_specs", "load_node_defaults", "node_only_section"]

_ATTR = re.compile(r"^\s{4,}([a-z_][a-z0-9_]*(?:\s*,\s*[a-z_][a-z0-9_]*)*):\s*(.*)$")


def attribute_docs(cls: type) -> dict[str, str]:
    """Field name → description from the ``Attributes:`` section of ``cls.__doc__``.

    Lines ``name: text`` or ``a, b: text`` start an entry; deeper-indented lines continue it.
    """
    doc = cls.__doc__ or ""
    if "Attributes:" not in doc:
        return {}
    out: dict[str, str] = {}
    current: list[str] = []
    indent = None
    for line in doc.split("Attributes:", 1)[1].splitlines():
        if not line.strip():
            continue
        m = _ATTR.match(line)
        this_indent = len(line) - len(line.lstrip())
        if m and (indent is None or this_indent <= indent):
            indent = this_indent
            current = [n.strip() for n in m.group(1).split(",")]
            for name in current:
                text = m.group(2).strip()
                # "push_timeout, lift_timeout: [s]." → "push timeout [s]."
                out[name] = f"{name.replace('_', ' ')} {text}" if text.startswith("[") else text
        elif current and indent is not None and this_indent > indent:
            for name in current:
                out[name] += " " + line.strip()
        else:
            break
    return out


def dataclass_specs(
    cls: type,
    *,
    exclude: Iterable[str] = (),
    choices: Mapping[str, tuple[str, ...]] = {},
    prefix: str = "",
) -> list[ParamSpec]:
    """One ParamSpec per field of the dataclass ``cls`` (minus ``exclude``), described by its
    docstring (``see <class>`` when the docstring has no entry), named ``prefix + field``."""
    docs = attribute_docs(cls)
    skip = set(exclude)
    return [
        ParamSpec(
            prefix + f.name,
            docs.get(f.name, f"see {cls.__module__}.{cls.__name__}"),
            choices=choices.get(f.name, ()),
        )
        for f in dataclasses.fields(cls)
        if f.name not in skip
    ]


def node_only_section(node_name: str) -> str:
    """Top-level key of the node-only section of ``node_name``'s parameter file."""
    return f"/**/{node_name}"


def load_node_defaults(node_name: str, filename: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """(library keys, node-only keys) of ``config/<filename>``; a key in both is an error."""
    library = load_defaults(node_name, filename)
    node_only = load_defaults(node_only_section(node_name), filename)
    both = sorted(library.keys() & node_only.keys())
    if both:
        raise ConfigError(f"{filename}: keys {both} are in both {node_name} sections")
    return library, node_only
