"""balance_estimation: online balance-point estimation for legged robots.

Pure-Python algorithms on numpy arrays and Pinocchio models (no rclpy here); the ROS 2
nodes live in ``balance_estimators.nodes`` and only convert messages.
"""

from balance_estimators._kernel_cache import install as _install_kernel_cache
from balance_estimators.errors import (
    BalanceError,
    ConfigError,
    GainError,
    ModelError,
    SimError,
    StateError,
)
from balance_estimators.status import Status

# before any kernel module is imported: numba caches keyed on all kernel sources (see module)
_install_kernel_cache()

__all__ = [
    "BalanceError",
    "ConfigError",
    "GainError",
    "ModelError",
    "SimError",
    "StateError",
    "Status",
]
