"""_kernel_cache: after a callee's source changes, a cached caller in another module picks up
the new callee in a fresh process (numba alone reloads the stale caller)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

CALLEE = "from numba import njit\n\n\n@njit(cache=True)\ndef f():\n    return {value}\n"
CALLER = "from numba import njit\n\nfrom kpkg.a import f\n\n\n@njit(cache=True)\ndef g():\n    return f() + 0\n"
INIT = (
    "import os\nfrom pathlib import Path\n\n"
    "if os.environ.get('KERNEL_HOOK') == '1':\n"
    "    from balance_estimators._kernel_cache import install\n\n"
    "    install(Path(__file__).parent)\n"
)


def _package(tmp: Path) -> Path:
    pkg = tmp / "kpkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(INIT)
    (pkg / "a.py").write_text(CALLEE.format(value=1))
    (pkg / "b.py").write_text(CALLER)
    return pkg


def _run(tmp: Path, hook: bool) -> int:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_CACHE")}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp), str(ROOT)])
    env["KERNEL_HOOK"] = "1" if hook else "0"
    out = subprocess.run(
        [sys.executable, "-c", "import kpkg.b as b; print(b.g())"],
        env=env, cwd=tmp, capture_output=True, text=True, timeout=120, check=True,
    )  # fmt: skip
    return int(out.stdout.split()[-1])


def _edit_callee(pkg: Path, value: int) -> None:
    path = pkg / "a.py"
    path.write_text(CALLEE.format(value=value))
    st = path.stat()
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 2_000_000_000))  # a visibly newer file


def test_changed_callee_is_seen_by_a_cached_caller(tmp_path: Path) -> None:
    """Caller g (b.py) calls f (a.py), both cached; f's source changes from 1 to 2. Without
    the hook a fresh process still gets 1 (numba's stamp covers b.py only); with it, 2."""
    plain = _package(tmp_path / "plain")
    assert _run(plain.parent, hook=False) == 1
    _edit_callee(plain, 2)
    assert _run(plain.parent, hook=False) == 1, "numba now tracks callees: _kernel_cache moot?"

    hooked = _package(tmp_path / "hooked")
    assert _run(hooked.parent, hook=True) == 1
    _edit_callee(hooked, 2)
    assert _run(hooked.parent, hook=True) == 2
    assert _run(hooked.parent, hook=True) == 2  # and the refreshed cache is used from then on


def test_package_kernels_are_keyed_on_all_kernel_sources() -> None:
    """The suite's and the SFPE's kernels (callers of other modules' kernels) use the locator."""
    from balance_estimators import sfpe, suite

    for kernel in (suite._state_core, suite._batch_core_serial, sfpe.sfpe_core):
        assert type(kernel._cache._impl._locator).__name__ == "KernelSourceLocator"
