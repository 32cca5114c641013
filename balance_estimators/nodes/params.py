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

_NAME = r"[a-z_][a-z0-9_]*(?:\s*\[[^\]]*\])?"  # a field name, optionally with its [unit]
_NAMES = rf"{_NAME}(?:\s*,\s*{_NAME})*"
_ATTR = re.compile(rf"^\s{{4,}}({_NAMES}):\s*(.*)$")
_NAMES_GO_ON = re.compile(rf"^\s{{4,}}{_NAMES}\s*,\s*$")  # "a, b," then "c: text" below
_ONE_NAME = re.compile(r"([a-z_][a-z0-9_]*)(?:\s*(\[[^\]]*\]))?")


def _entry_lines(lines: Iterable[str]) -> list[str]:
    """The lines with a list of names broken after a comma joined to the line that goes on."""
    out: list[str] = []
    pending = ""
    for line in lines:
        if pending:
            line = pending + " " + line.strip()
            pending = ""
        if _NAMES_GO_ON.match(line):
            pending = line.rstrip()
            continue
        out.append(line)
    if pending:
        out.append(pending)
    return out


def attribute_docs(cls: type) -> dict[str, str]:
    """Field name → description from the ``Attributes:`` section of ``cls.__doc__``.

    Lines ``name: text``, ``a, b: text`` or ``a [unit], b [unit]: text`` start an entry (the
    list of names may break after a comma); deeper-indented lines continue it.
    """
    doc = cls.__doc__ or ""
    if "Attributes:" not in doc:
        return {}
    out: dict[str, str] = {}
    current: list[str] = []
    indent = None
    for line in _entry_lines(doc.split("Attributes:", 1)[1].splitlines()):
        if not line.strip():
            continue
        m = _ATTR.match(line)
        this_indent = len(line) - len(line.lstrip())
        if m and (indent is None or this_indent <= indent):
            indent = this_indent
            current = []
            text = m.group(2).strip()
            entry = list(_ONE_NAME.finditer(m.group(1)))
            for n in entry:
                name, unit = n.group(1), n.group(2)
                current.append(name)
                words = name.replace("_", " ")
                # "com_kp [1/s²], com_kd [1/s]: text" → "com kp [1/s²]: text";
                # "push_timeout, lift_timeout: [s]." → "push timeout [s].";
                # "foot_weight, com_weight: text" → "foot weight: text" (which one it is)
                if unit:
                    out[name] = f"{words} {unit}: {text}"
                elif text.startswith("["):
                    out[name] = f"{words} {text}"
                elif len(entry) > 1:
                    out[name] = f"{words}: {text}"
                else:
                    out[name] = text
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
    read_only: Iterable[str] = (),
) -> list[ParamSpec]:
    """One ParamSpec per field of the dataclass ``cls`` (minus ``exclude``), described by its
    docstring, named ``prefix + field``; the fields in ``read_only`` cannot be changed at run
    time (those the library reads only when it is built or reset).

    Raises:
        ConfigError: a field has no entry in the ``Attributes:`` section of the docstring (its
            parameter would go out without a description), or ``read_only`` names a field
            ``cls`` does not have.
    """
    docs = attribute_docs(cls)
    skip = set(exclude)
    names = [f.name for f in dataclasses.fields(cls) if f.name not in skip]
    undocumented = [n for n in names if not docs.get(n, "").strip()]
    if undocumented:
        raise ConfigError(
            f"{cls.__module__}.{cls.__name__}: fields {undocumented} have no description in "
            'the "Attributes:" section of its docstring (expected "name: text" or '
            '"name [unit]: text" lines)'
        )
    frozen = set(read_only)
    unknown = sorted(frozen - set(names))
    if unknown:
        raise ConfigError(f"{cls.__name__} has no fields {unknown} (read_only); fields: {names}")
    return [
        ParamSpec(prefix + n, docs[n], choices=choices.get(n, ()), read_only=n in frozen)
        for n in names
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
