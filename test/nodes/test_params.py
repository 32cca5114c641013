"""Parameter descriptions from the library dataclasses' docstrings (nodes/params.py): every
parameter of the tracking, gait and estimator nodes goes out with a real description, and a
field without one is an error instead of a silent "see <class>"."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from balance_estimators.errors import ConfigError
from balance_estimators.nodes.params import attribute_docs, dataclass_specs


def _node_params() -> list[tuple[str, str, str]]:
    from balance_estimators.nodes import estimator_node, gait_node, tracking_node

    return [
        (mod.NODE_NAME, spec.name, spec.description)
        for mod in (tracking_node, gait_node, estimator_node)
        for spec in mod.PARAMS
    ]


@pytest.mark.parametrize(("node", "name", "description"), _node_params())
def test_every_node_parameter_has_a_real_description(
    node: str, name: str, description: str
) -> None:
    """Not empty, not a pointer to the class ("see ...QpParameters")."""
    assert len(description.strip()) >= 8, (node, name, description)
    assert not description.startswith("see "), (node, name, description)


def test_the_qp_gains_and_weights_are_described() -> None:
    """The lines "com_kp [1/s²], com_kd [1/s]: ..." and a list of names broken after a comma
    ("contact_weight, ...,\\n posture_weight: ...") of QpParameters' docstring, and every
    entry after them (they used to end the parse at com_kp)."""
    from balance_estimators.control.momentum_qp import QpParameters

    docs = attribute_docs(QpParameters)
    assert docs["com_kp"] == "com kp [1/s²]: COM acceleration feedback."
    assert docs["com_kd"] == "com kd [1/s]: COM acceleration feedback."
    assert docs["posture_weight"].startswith("posture weight: task weights w_i")
    assert docs["contact_weight"].startswith("contact weight: task weights w_i")
    assert "ProxQP absolute tolerance" in docs["eps_abs"]


@dataclass(frozen=True)
class _Documented:
    """Example.

    Attributes:
        gain [1/s], damping [1/s²]: feedback.
        first, second,
            third: three names, one text.
        period: [s].
    """

    gain: float = 1.0
    damping: float = 1.0
    first: float = 1.0
    second: float = 1.0
    third: float = 1.0
    period: float = 1.0


@dataclass(frozen=True)
class _Undocumented:
    """Example.

    Attributes:
        gain: feedback [1/s].
    """

    gain: float = 1.0
    forgotten: float = 1.0


def test_names_with_units_and_lists_broken_after_a_comma() -> None:
    docs = attribute_docs(_Documented)
    assert docs == {
        "gain": "gain [1/s]: feedback.",
        "damping": "damping [1/s²]: feedback.",
        "first": "first: three names, one text.",
        "second": "second: three names, one text.",
        "third": "third: three names, one text.",
        "period": "period [s].",
    }


def test_a_field_without_a_description_is_an_error() -> None:
    with pytest.raises(ConfigError, match=r"_Undocumented: fields \['forgotten'\]"):
        dataclass_specs(_Undocumented)
    assert [s.name for s in dataclass_specs(_Undocumented, exclude=("forgotten",))] == ["gain"]


def test_read_only_fields() -> None:
    specs = {s.name: s for s in dataclass_specs(_Documented, read_only=("period",))}
    assert specs["period"].read_only and not specs["gain"].read_only
    with pytest.raises(ConfigError, match="no fields"):
        dataclass_specs(_Documented, read_only=("perod",))
