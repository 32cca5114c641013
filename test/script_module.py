"""Load a file of ``scripts/`` as a module for its tests."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def load_script(stem: str, module_name: str | None = None) -> ModuleType:
    """``scripts/<stem>.py`` as module ``module_name`` (default ``stem``), registered in
    ``sys.modules``: dataclasses look their module up there, and worker pools pickle the
    script's functions by module name."""
    name = module_name or stem
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{stem}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
