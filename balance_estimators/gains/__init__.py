"""Generalized gains and gain-based mechanism design (thesis sections 2.4, 5 and 6).

Velocity gains Gv, Gω (eqs. 2.11–2.14, 5.3–5.4), momentum gains Gm, Go (5.5–5.9), the
spatial gain Gh (5.10–5.14), the actuated centroidal momentum matrix CĀa (5.15–5.16), the
generalized gain of Table 5.1 (5.17–5.18), weighted induced-norm objectives (5.20–5.30),
parameterized mechanism families (chapter 6) and a parallel, seeded optimizer (5.19).

The two calls a caller (and the ROS node) needs::

    evaluate(family, parameters, poses, gain, norm, weights, aggregate) -> EvaluateResult
    optimize(family, bounds, poses, gain, norm, weights, aggregate, method, seed,
             max_generations, population, executor, on_generation) -> OptimizeResult
"""

from balance_estimators._setup import require_setup

require_setup("balance-gains")

from balance_estimators.gains.evaluate import (
    EvaluateResult,
    GainObjective,
    GainWeights,
    evaluate,
    make_objective,
)
from balance_estimators.gains.families import (
    FAMILIES,
    IP2,
    IP3,
    Biped3,
    Biped5Planar,
    Biped5Spatial,
    Family,
    get_family,
)
from balance_estimators.gains.generalized import GAIN_NAMES, GainSpec, generalized_gain, parse_gain
from balance_estimators.gains.hbar import HBar, hbar
from balance_estimators.gains.momentum import MomentumGains, momentum_gains
from balance_estimators.gains.objectives import NORMS, induced_norm, pose_objectives
from balance_estimators.gains.optimizer import (
    METHODS,
    GenerationReport,
    OptimizeResult,
    SerialExecutor,
    optimize,
)
from balance_estimators.gains.spatial import SpatialGains, spatial_gains
from balance_estimators.gains.velocity import VelocityGains, velocity_gains

__all__ = [
    "FAMILIES",
    "GAIN_NAMES",
    "IP2",
    "IP3",
    "METHODS",
    "NORMS",
    "Biped3",
    "Biped5Planar",
    "Biped5Spatial",
    "EvaluateResult",
    "Family",
    "GainObjective",
    "GainSpec",
    "GainWeights",
    "GenerationReport",
    "HBar",
    "MomentumGains",
    "OptimizeResult",
    "SerialExecutor",
    "SpatialGains",
    "VelocityGains",
    "evaluate",
    "generalized_gain",
    "get_family",
    "hbar",
    "induced_norm",
    "make_objective",
    "momentum_gains",
    "optimize",
    "parse_gain",
    "pose_objectives",
    "spatial_gains",
    "velocity_gains",
]
