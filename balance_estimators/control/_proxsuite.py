"""proxsuite, imported with its generic (SSE2) build so that QP solutions are reproducible.

proxsuite ships three builds of its solver (generic, AVX2, AVX-512) and on import loads the
widest one the CPU supports. The vectorized builds give solutions that differ in the last bits
for bit-identical problem data depending on the alignment of the solver's heap work memory
(measured 2026-12-25: a 3 s lockstep push run ended with 4 distinct final COMs ~1e-4 m apart
over 10 processes on an AVX-512 machine; identical with ASLR off), and they also differ from
each other, so a run reproduced only on the same machine, and only by chance. The generic
build's results do not depend on where its memory lands (6 of 6 processes with different hash
seeds bit-identical; whether a whole run also replays across CPU models was not checked), and
the biped's QP (≈ 70 variables) solves as fast with it.

This relies on proxsuite 0.8.0's ``__init__`` (its ``instructionset.has_AVX512F`` /
``has_AVX2`` probe and ``_submodule``): re-check it when the pin in requirements.txt moves.

The choice is made by hiding proxsuite's CPU probe before its first import. Set
``BALANCE_PROXSUITE_BUILD=native`` to let proxsuite pick its vectorized build. If proxsuite was
already imported (by the caller) with a vectorized build, that build is used and a warning
says the runs are not bit-reproducible; the two builds cannot share one process.
"""

from __future__ import annotations

import os
import sys
import types
import warnings

from balance_estimators.errors import ConfigError

GENERIC = "proxsuite.proxsuite_pywrap"
ENV = "BALANCE_PROXSUITE_BUILD"


def _import_generic() -> types.ModuleType:
    """proxsuite with its generic build (or proxsuite's own choice, see the module docstring)."""
    choice = os.environ.get(ENV, "generic")
    if choice not in ("generic", "native"):
        raise ConfigError(f'{ENV} must be "generic" or "native", got "{choice}"')
    probe = "proxsuite.instructionset"
    if choice == "generic" and "proxsuite" not in sys.modules:
        hidden = types.ModuleType(probe)
        hidden.has_AVX512F = hidden.has_AVX2 = lambda: False  # type: ignore[attr-defined]
        real = sys.modules.get(probe)
        sys.modules[probe] = hidden
        try:
            import proxsuite
        finally:
            if real is None:
                del sys.modules[probe]
            else:
                sys.modules[probe] = real
    import proxsuite

    if choice == "generic" and not getattr(proxsuite, "_submodule", None):
        # This proxsuite has no generic build: import it again with its own choice.
        del sys.modules["proxsuite"]
        import proxsuite

        if getattr(proxsuite, "_submodule", None):
            warnings.warn(
                "proxsuite has no generic build: the momentum QP uses its vectorized build and "
                "runs are not bit-reproducible across processes",
                RuntimeWarning,
                stacklevel=3,
            )
            return proxsuite
    build = getattr(proxsuite, "_submodule", None)
    if not build:
        raise ImportError("proxsuite has no build this machine can load (proxsuite._submodule)")
    name = getattr(build, "__name__", "?")
    if choice == "generic" and name != GENERIC:
        warnings.warn(
            f"proxsuite was imported before balance_estimators with its {name} build: momentum "
            "QP solutions depend on memory alignment, runs are not bit-reproducible across "
            "processes (import balance_estimators.control.momentum_qp first)",
            RuntimeWarning,
            stacklevel=3,
        )
    return proxsuite


proxsuite = _import_generic()
BUILD: str = getattr(getattr(proxsuite, "_submodule", None), "__name__", "?")
