"""The momentum QP runs on proxsuite's generic build: lockstep runs replay bit for bit.

proxsuite's AVX2/AVX-512 builds return last-bit-different solutions for identical problems
depending on the alignment of their heap memory, which differs between processes (ASLR, hash
seed); a lockstep push run then ends elsewhere in each process. These tests run the same short
push recovery in separate processes and compare the bytes of the COM trajectories.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from balance_estimators.control import _proxsuite

RUN = """
import hashlib
from balance_estimators.control._proxsuite import BUILD
from balance_estimators.gait.runner import Push, run, scenario
r = run(scenario(duration=0.5, pushes=[Push(0.1, (120.0, 0.0, 0.0))]))
print(BUILD, hashlib.sha1(r.com.tobytes()).hexdigest(), r.steps_taken)
"""


def _python(code: str, **env: str) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter without the developer's build choice (+ ``env``)."""
    full = {k: v for k, v in os.environ.items() if k != _proxsuite.ENV}
    full.update(env)
    return subprocess.run(
        [sys.executable, "-c", code], env=full, capture_output=True, text=True, timeout=300
    )


def _skip_without_vectorized_build() -> None:
    own = _python("import proxsuite; print(proxsuite._submodule.__name__)")
    if own.stdout.strip() == _proxsuite.GENERIC:
        pytest.skip("this CPU has no AVX2: proxsuite's own choice is the generic build")


def test_generic_build_is_loaded() -> None:
    if os.environ.get(_proxsuite.ENV, "generic") != "generic":
        pytest.skip(f"{_proxsuite.ENV} is set to {os.environ[_proxsuite.ENV]!r} here")
    assert _proxsuite.BUILD == _proxsuite.GENERIC
    assert _proxsuite.proxsuite.proxqp.dense.QP(3, 0, 0).model.dim == 3
    # proxsuite's own CPU probe is back in place for anyone importing it afterwards.
    probe = sys.modules.get("proxsuite.instructionset")
    assert probe is None or hasattr(probe, "__file__")


def test_lockstep_run_is_bit_identical_across_processes() -> None:
    # Three processes with different hash seeds (and, under ASLR, different heap layouts): with
    # the AVX-512 build 0.5 s of this run gave 3 distinct trajectories over 4 processes.
    results = set()
    for seed in (1, 2, 3):
        out = _python(RUN, PYTHONHASHSEED=str(seed))
        assert out.returncode == 0 and out.stdout.strip(), out.stderr[-2000:]
        results.add(out.stdout.strip().splitlines()[-1])
    assert len(results) == 1, results
    (line,) = results
    assert line.startswith(_proxsuite.GENERIC + " ")


def test_bad_build_choice_is_a_clear_error() -> None:
    out = _python("import balance_estimators.control.momentum_qp", **{_proxsuite.ENV: "avx"})
    assert out.returncode != 0
    assert "ConfigError" in out.stderr
    assert f'{_proxsuite.ENV} must be "generic" or "native", got "avx"' in out.stderr


def test_proxsuite_imported_first_warns() -> None:
    _skip_without_vectorized_build()
    out = _python(
        "import warnings, proxsuite\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        "    from balance_estimators.control import _proxsuite\n"
        "print(_proxsuite.BUILD, any('not bit-reproducible' in str(w.message) for w in caught))\n"
    )
    assert out.returncode == 0, out.stderr[-2000:]
    build, warned = out.stdout.split()
    assert build != _proxsuite.GENERIC and warned == "True"


def test_a_proxsuite_without_the_generic_build_falls_back_with_a_warning() -> None:
    _skip_without_vectorized_build()
    out = _python(
        "import sys, warnings\n"
        "class NoGeneric:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name == 'proxsuite.proxsuite_pywrap':\n"
        "            raise ModuleNotFoundError(name)\n"
        "sys.meta_path.insert(0, NoGeneric())\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    warnings.simplefilter('always')\n"
        "    from balance_estimators.control import _proxsuite\n"
        "print(_proxsuite.BUILD, any('no generic build' in str(w.message) for w in caught))\n"
        "print(_proxsuite.proxsuite.proxqp.dense.QP(3, 0, 0).model.dim)\n"
    )
    assert out.returncode == 0, out.stderr[-2000:]
    build, warned, dim = out.stdout.split()
    assert build != _proxsuite.GENERIC and warned == "True" and dim == "3"


def test_no_loadable_build_is_an_import_error() -> None:
    out = _python(
        "import sys\n"
        "class NoBuild:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.startswith('proxsuite.proxsuite_pywrap'):\n"
        "            raise ModuleNotFoundError(name)\n"
        "sys.meta_path.insert(0, NoBuild())\n"
        "from balance_estimators.control import _proxsuite\n"
    )
    assert out.returncode != 0
    assert "ImportError: proxsuite has no build this machine can load" in out.stderr


def test_a_run_replays_bit_for_bit_after_other_runs_in_the_same_process() -> None:
    # A campaign worker runs many tasks in one process: its result must not depend on them.
    from balance_estimators.gait.runner import Push, run, scenario

    def com_bytes() -> bytes:
        return run(scenario(duration=0.5, pushes=[Push(0.1, (120.0, 0.0, 0.0))])).com.tobytes()

    first = com_bytes()
    run(scenario(duration=0.6, cmd_vel=((0.1, 0.2, 0.0),)))
    run(scenario(duration=0.5, pushes=[Push(0.2, (0.0, 150.0, 0.0))]))
    assert com_bytes() == first
