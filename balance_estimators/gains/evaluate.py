"""Evaluate a gain objective of a family at one design: ``J(x)`` of eqs. (5.20)–(5.30).

:class:`GainObjective` is the picklable objective the optimizer ships to its workers; it
evaluates all key poses of one design in one batched computation (H-bar blocks (5.1) by
:meth:`Family.hbar`, gains by Table 5.1, weighted induced norms (5.30), aggregate (5.20)).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_estimators.errors import GainError
from balance_estimators.gains.families import Family, get_family
from balance_estimators.gains.generalized import GainSpec, generalized_gain, parse_gain
from balance_estimators.gains.objectives import (
    Aggregate,
    Norm,
    aggregate_objective,
    check_aggregate,
    check_norm,
    check_weight,
    pose_objectives,
)

__all__ = ["EvaluateResult", "GainObjective", "GainWeights", "evaluate", "make_objective"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class GainWeights:
    """Weights of eq. (5.30): ``output`` = W_G (n_G×n_G), ``input`` = W_a (na×na).

    Either may be None (identity). Both must be symmetric positive definite.
    """

    output: ArrayLike | None = None
    input: ArrayLike | None = None


WeightsLike = GainWeights | Sequence[ArrayLike | None] | Mapping[str, Any] | None


def _weights(weights: WeightsLike) -> GainWeights:
    if weights is None:
        return GainWeights()
    if isinstance(weights, GainWeights):
        return weights
    if isinstance(weights, Mapping):
        unknown = set(weights) - {"output", "input", "output_weights", "input_weights"}
        if unknown:
            raise GainError(f"weights: unknown keys {sorted(unknown)}; expected output, input")
        return GainWeights(
            output=weights.get("output", weights.get("output_weights")),
            input=weights.get("input", weights.get("input_weights")),
        )
    seq = list(weights)
    if len(seq) != 2:
        raise GainError("weights: expected (output_weights, input_weights)")
    return GainWeights(output=seq[0], input=seq[1])


@dataclass(frozen=True, eq=False)
class GainObjective:
    """The global objective ``J(x)`` of one family, key-pose set, gain, norm and weights.

    Calling it with a parameter vector returns ``J(x)`` (to be maximized, eq. 5.19): the
    aggregate of the pose objectives, in which a singular pose (``|c| = 0`` for Gω) counts
    as ``inf``. With ``mean`` one singular pose makes ``J(x)`` ``inf``; ``min`` is ``inf``
    only when every pose is singular and ``median`` when a middle value is (the min is the
    worst-case gain, which an unbounded gain at one pose does not lower).
    """

    family: Family
    poses: FloatArray
    spec: GainSpec
    norm: Norm
    output_weight: FloatArray | None
    input_weight: FloatArray | None
    aggregate: Aggregate

    def gains(self, x: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Gain matrices (N, n_G, na) and singular flags (N,) of design ``x``."""
        x = self.family.repair(np.asarray(x, dtype=np.float64))
        gg = generalized_gain(self.family.hbar(x, self.poses), self.spec)
        return gg.G, gg.singular

    def per_pose(self, x: FloatArray) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
        """Pose objectives ``J_W(q, x)`` (eq. 5.30), gain matrices and singular flags."""
        G, singular = self.gains(x)
        J = pose_objectives(G, self.norm, self.output_weight, self.input_weight)
        return J, G, singular

    def __call__(self, x: FloatArray) -> float:
        J, _, _ = self.per_pose(x)
        return aggregate_objective(J, self.aggregate)


def make_objective(
    family: str | Family,
    poses: ArrayLike | None = None,
    gain: str = "Go",
    norm: str | int | float = "2",
    weights: WeightsLike = None,
    aggregate: str = "mean",
) -> GainObjective:
    """Validate the query and build its :class:`GainObjective`.

    Raises:
        GainError: naming the field (family, poses, gain, norm, output_weights,
            input_weights, aggregate) on malformed input.
    """
    fam = get_family(family)
    P = fam.check_poses(poses)
    spec = parse_gain(gain, fam.planar)
    w = _weights(weights)
    return GainObjective(
        family=fam,
        poses=P,
        spec=spec,
        norm=check_norm(norm),
        output_weight=check_weight(w.output, len(spec.rows), "output_weights"),
        input_weight=check_weight(w.input, fam.na, "input_weights"),
        aggregate=check_aggregate(aggregate),
    )


@dataclass(frozen=True, eq=False)
class EvaluateResult:
    """A gain objective evaluated at one design.

    Attributes:
        family: family name.
        parameters: the (repaired) design parameters x.
        gain: gain label, e.g. ``"Go:xy"``.
        norm: ``"1"``, ``"2"`` or ``"inf"``.
        aggregate: ``"mean"``, ``"min"`` or ``"median"``.
        objective: the global objective J(x) (eq. 5.20), the aggregate of ``per_pose``
            with singular poses counted as ``inf``: ``inf`` for ``mean`` if any pose is
            singular, for ``min`` only if all are, for ``median`` if a middle value is.
        per_pose: (N,) pose objectives J_W(q, x) (eq. 5.30).
        gains: (N, n_G, na) gain matrices G_a (eq. 5.18).
        singular: (N,) True where the gain is undefined (``|c| = 0`` for Gω).
        poses: (N, pose_dim) the key poses.
    """

    family: str
    parameters: FloatArray
    gain: str
    norm: str
    aggregate: str
    objective: float
    per_pose: FloatArray
    gains: FloatArray
    singular: NDArray[np.bool_]
    poses: FloatArray

    @property
    def any_singular(self) -> bool:
        """True when at least one key pose is singular."""
        return bool(np.any(self.singular))


def evaluate(
    family: str | Family,
    parameters: ArrayLike | None = None,
    poses: ArrayLike | None = None,
    gain: str = "Go",
    norm: str | int | float = "2",
    weights: WeightsLike = None,
    aggregate: str = "mean",
) -> EvaluateResult:
    """Gain matrices and objectives of design ``parameters`` at ``poses``.

    Args:
        family: a family name (``ip2``, ``ip3``, ``biped3``, ``biped5_2d``, ``biped5_3d``)
            or a :class:`Family` (e.g. a ``PinocchioFamily``).
        parameters: design x (None: the family's nominal design).
        poses: (N, pose_dim) key poses (None: the family's default set).
        gain: a Table 5.1 gain with optional direction suffix (``"Go:xy"``).
        norm: induced norm ``1``, ``2`` or ``inf`` (eqs. 5.26–5.30).
        weights: ``GainWeights(output=W_G, input=W_a)`` or ``(W_G, W_a)`` (eq. 5.30).
        aggregate: ``mean`` (5.20), ``min`` or ``median``.

    Raises:
        GainError: naming the field on malformed input, and the parameter when the design
            is outside its physical range (``Family.limits``, e.g. a negative mass).
    """
    obj = make_objective(family, poses, gain, norm, weights, aggregate)
    x = obj.family.repair(obj.family.check_parameters(parameters))
    J, G, singular = obj.per_pose(x)
    return EvaluateResult(
        family=obj.family.name,
        parameters=x,
        gain=obj.spec.label,
        norm=obj.norm,
        aggregate=obj.aggregate,
        objective=aggregate_objective(J, obj.aggregate),
        per_pose=J,
        gains=G,
        singular=singular,
        poses=obj.poses,
    )
