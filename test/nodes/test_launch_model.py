"""Launch files hand their robot-model argument to every node that loads a robot model.

A node the argument does not reach keeps its YAML default (biped): with ``model:=humanoid``
sim.launch.py's gait_node rejected every humanoid joint state, and a bag recorded with
``record:=true`` named the wrong model for balance-analyze. The launch files are parsed (AST),
as launch_ros is not a dependency of the test environment; which parameter takes the model
comes from each node's own parameter specs.
"""

from __future__ import annotations

import ast
import importlib
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LAUNCH_FILES = sorted((ROOT / "launch").glob("*.launch.py"))
MODEL_PARAMETERS = ("robot_model", "model")  # sim_bridge's is "model"
MODEL_ARGUMENTS = ("model", "robot_model")
KNOWN_MISSING: set[tuple[str, str]] = set()  # (launch file, executable) not fixed yet


def _console_scripts() -> dict[str, str]:
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from install_ament import read_setup
    finally:
        sys.path.pop(0)
    _, _, scripts = read_setup()
    pairs = (s.split("=", 1) for s in scripts)
    return {name.strip(): target.strip().split(":")[0] for name, target in pairs}


def _model_parameter(module_name: str) -> str | None:
    """The parameter by which the node of ``module_name`` is given its robot model, if any."""
    module = importlib.import_module(module_name)
    specs = getattr(module, "PARAMS", None)
    if specs is None:
        return None
    names = {s.name for s in specs}
    return next((p for p in MODEL_PARAMETERS if p in names), None)


def _launch_config(value: ast.expr, names: dict[str, ast.expr]) -> str | None:
    """The argument of ``LaunchConfiguration("x")`` (directly or through a local name)."""
    if isinstance(value, ast.Name) and value.id in names:
        value = names[value.id]
    if (
        isinstance(value, ast.Call)
        and isinstance(value.func, ast.Name)
        and value.func.id == "LaunchConfiguration"
        and value.args
        and isinstance(value.args[0], ast.Constant)
    ):
        return str(value.args[0].value)
    return None


def _launch(path: Path) -> tuple[str | None, dict[str, dict[str, str | None]]]:
    """(the model launch argument, executable → {parameter: launch argument it gets})."""
    tree = ast.parse(path.read_text(), str(path))
    names = {
        t.id: n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Assign)
        for t in n.targets
        if isinstance(t, ast.Name)
    }
    argument = None
    nodes: dict[str, dict[str, str | None]] = {}
    for call in ast.walk(tree):
        if not (isinstance(call, ast.Call) and isinstance(call.func, ast.Name)):
            continue
        if call.func.id == "DeclareLaunchArgument" and call.args:
            arg = call.args[0]
            if isinstance(arg, ast.Constant) and arg.value in MODEL_ARGUMENTS:
                argument = str(arg.value)
        kw = {k.arg: k.value for k in call.keywords if k.arg}
        exe = kw.get("executable")
        if call.func.id == "Node" and isinstance(exe, ast.Constant):
            given: dict[str, str | None] = {}
            params = kw.get("parameters")
            for item in params.elts if isinstance(params, ast.List) else []:
                if isinstance(item, ast.Dict):
                    for key, value in zip(item.keys, item.values, strict=True):
                        if isinstance(key, ast.Constant):
                            given[str(key.value)] = _launch_config(value, names)
            nodes[str(exe.value)] = given
    return argument, nodes


def _cases() -> list[object]:
    scripts = _console_scripts()
    cases: list[object] = []
    for path in LAUNCH_FILES:
        argument, nodes = _launch(path)
        if argument is None:
            continue  # a launch file without a model argument (gains.launch.py)
        for exe in sorted(nodes):
            parameter = _model_parameter(scripts[exe])
            if parameter is None:
                continue
            marks = (
                [pytest.mark.xfail(strict=True, reason="not fixed yet: see KNOWN_MISSING")]
                if (path.name, exe) in KNOWN_MISSING
                else []
            )
            cases.append(
                pytest.param(path, exe, parameter, argument, marks=marks, id=f"{path.name}-{exe}")
            )
    return cases


def test_the_launch_files_have_model_cases() -> None:
    """The check below covers the closed-loop launch files' model-loading nodes."""
    ids = {c.id for c in _cases()}  # type: ignore[attr-defined]
    for exe in ("sim_bridge", "estimator_node", "gait_node", "tracking_node", "bag_recorder"):
        assert f"sim.launch.py-{exe}" in ids and f"balance.launch.py-{exe}" in ids, ids
    assert "estimator.launch.py-estimator_node" in ids


@pytest.mark.parametrize(("path", "exe", "parameter", "argument"), _cases())
def test_every_model_loading_node_gets_the_launch_model(
    path: Path, exe: str, parameter: str, argument: str
) -> None:
    """The node's parameters carry {parameter: LaunchConfiguration(<the model argument>)}."""
    _, nodes = _launch(path)
    given = nodes[exe]
    assert parameter in given, f'{path.name}: {exe} is not given "{parameter}" (YAML default)'
    assert given[parameter] == argument, (
        f'{path.name}: {exe} gets "{parameter}" from {given[parameter]!r}, not the '
        f'"{argument}" launch argument'
    )
