"""The ROS 2 package itself: manifests, declared imports, ament layout, launch files, set-up."""

from __future__ import annotations

import ast
import importlib.metadata
import importlib.util
import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tools"))
from install_ament import read_setup  # noqa: E402

PACKAGE, DATA_FILES, CONSOLE_SCRIPTS = read_setup()
EXECUTABLES = {s.split("=")[0].strip(): s.split("=")[1].strip() for s in CONSOLE_SCRIPTS}
NODES = {k: v for k, v in EXECUTABLES.items() if ".nodes." in v or v.startswith("sim_bridge.node")}
FIRST_PARTY = {
    "balance_estimators",
    "sim_bridge",
    "balance_msgs",
    "install_ament",
    "fix_ros_wheels",
}
SOURCE_DIRS = ["balance_estimators", "sim_bridge", "launch", "tools", "benchmarks", "scripts"]


def _manifest_depends(path: Path) -> set[str]:
    from catkin_pkg.package import parse_package

    pkg = parse_package(str(path))
    deps = pkg.build_depends + pkg.exec_depends + pkg.test_depends + pkg.buildtool_depends
    return {d.name for d in deps} | {d.name for d in pkg.build_export_depends}


@pytest.mark.parametrize("manifest", ["package.xml", "msg_schemas/package.xml"])
def test_package_xml_validates(manifest: str) -> None:
    """Both manifests are format 3 and pass catkin_pkg's validation."""
    from catkin_pkg.package import parse_package

    pkg = parse_package(str(ROOT / manifest))
    pkg.validate()
    assert pkg.package_format == 3
    assert pkg.name == {"package.xml": PACKAGE, "msg_schemas/package.xml": "balance_msgs"}[manifest]


def _imports() -> dict[str, set[str]]:
    """Top-level module name → files importing it, over every Python source of the package."""
    found: dict[str, set[str]] = {}
    for d in SOURCE_DIRS:
        for path in (ROOT / d).rglob("*.py"):
            tree = ast.parse(path.read_text(), str(path))
            for node in ast.walk(tree):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                for n in names:
                    found.setdefault(n.split(".")[0], set()).add(str(path.relative_to(ROOT)))
    return found


def _normalize(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_import_is_declared() -> None:
    """Each third-party import is in requirements.txt (pinned) or a package.xml dependency."""
    pinned = {
        _normalize(line.split("==")[0])
        for line in (ROOT / "requirements.txt").read_text().splitlines()
        if "==" in line and not line.startswith("#")
    }
    depends = _manifest_depends(ROOT / "package.xml")
    ros_keys = {_normalize(d.removeprefix("python3-").removesuffix("-pip")) for d in depends}
    dists = importlib.metadata.packages_distributions()
    undeclared = {}
    for module, files in _imports().items():
        if module in sys.stdlib_module_names or module in FIRST_PARTY or module == "__future__":
            continue
        if (
            module in depends
        ):  # a ROS package imported by its own name (rclpy, geometry_msgs, launch)
            continue
        candidates = {_normalize(d) for d in dists.get(module, [])} | {_normalize(module)}
        if candidates & (pinned | ros_keys):
            continue
        undeclared[module] = sorted(files)
    assert not undeclared, (
        f"imports declared neither in requirements.txt nor package.xml: {undeclared}"
    )


def test_requirements_are_pinned_and_locked() -> None:
    """Every requirement is an exact pin, and the lock (constraints.txt) agrees with it."""
    lock = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if "==" in line:
            name, ver = line.split("==")
            lock[_normalize(name)] = ver.strip()
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        line = line.split("#")[0].strip()
        if not line:
            continue
        assert re.fullmatch(r"[A-Za-z0-9_.\[\]-]+==[A-Za-z0-9_.+-]+", line), (
            f"not an exact pin: {line}"
        )
        name, ver = line.split("==")
        name = _normalize(name.split("[")[0])
        assert lock.get(name) == ver, (
            f"{name}=={ver} is not what constraints.txt locks ({lock.get(name)})"
        )


def _prefix() -> Path:
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(PACKAGE))


@pytest.mark.parametrize("exe", sorted(EXECUTABLES))
def test_executable_resolves_like_ros2_run(exe: str) -> None:
    """`ros2 run balance_estimation EXE` resolves: ament index → prefix → lib/balance_estimation/EXE."""
    from ament_index_python.packages import get_package_share_directory

    prefix = _prefix()
    path = prefix / "lib" / PACKAGE / exe
    assert path.is_file() and os.access(path, os.X_OK), f"{path} is not an executable file"
    assert (Path(get_package_share_directory(PACKAGE)) / "package.xml").is_file()
    module = EXECUTABLES[exe].split(":")[0]
    assert importlib.util.find_spec(module) is not None, f"{exe}: module {module} does not exist"


@pytest.mark.dds
@pytest.mark.parametrize("exe", sorted(NODES))
def test_node_starts_and_exits_cleanly_on_sigint(exe: str) -> None:
    """Each node comes up (logs its parameters), and Ctrl-C ends it with exit code 0, no traceback."""
    path = _prefix() / "lib" / PACKAGE / exe
    proc = subprocess.Popen(
        [str(path)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    assert proc.stdout is not None
    lines = []
    for _ in range(200):
        line = proc.stdout.readline()
        lines.append(line)
        if not line or " up" in line:
            break
    assert any(" up" in line for line in lines), f"{exe} did not come up:\n{''.join(lines)}"
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, f"{exe} exited with {proc.returncode}:\n{''.join(lines)}{out}"
    assert "Traceback" not in "".join(lines) + out


def test_data_files_are_installed() -> None:
    """The ament marker, package.xml, config and launch files are in the installed share tree."""
    prefix = _prefix()
    for dest, files in DATA_FILES:
        for f in files:
            assert (prefix / dest / Path(f).name).is_file(), f"{dest}/{Path(f).name} not installed"
    assert (prefix / "share/ament_index/resource_index/packages" / PACKAGE).is_file()


def _launch_nodes(path: Path) -> list[tuple[str, str]]:
    """(package, executable) of every launch_ros Node(...) in a launch file, found by parsing it."""
    tree = ast.parse(path.read_text(), str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            kw = {k.arg: k.value for k in node.keywords if k.arg}
            if "executable" in kw:
                exe = kw["executable"]
                pkg = kw.get("package")
                found.append(
                    (
                        pkg.value if isinstance(pkg, ast.Constant) else PACKAGE,
                        exe.value if isinstance(exe, ast.Constant) else "<dynamic>",
                    )
                )
    return found


LAUNCH_FILES = sorted((ROOT / "launch").glob("*.launch.py"))


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=[p.name for p in LAUNCH_FILES])
def test_launch_file_names_only_existing_executables(path: Path) -> None:
    """Each launch file parses, defines generate_launch_description, and runs only real executables."""
    tree = ast.parse(path.read_text(), str(path))
    assert any(
        isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description"
        for n in tree.body
    )
    nodes = _launch_nodes(path)
    assert nodes, f"{path.name} starts no node"
    for pkg, exe in nodes:
        assert pkg == PACKAGE and exe in EXECUTABLES, f"{path.name}: {pkg}/{exe} does not exist"


def _bin_without(*missing: str, tmp: Path) -> str:
    """A PATH directory with the tools bootstrap.sh needs, minus ``missing``."""
    tmp.mkdir(parents=True, exist_ok=True)
    for tool in [
        "bash",
        "dirname",
        "cat",
        "sha256sum",
        "cut",
        "python3",
        "cmake",
        "make",
        "cc",
        "c++",
    ]:
        if tool in missing:
            continue
        src = shutil.which(tool) if tool != "python3" else sys.executable
        if src:
            (tmp / tool).symlink_to(src)
    return str(tmp)


@pytest.mark.parametrize(
    ("missing", "expected"),
    [(("cmake",), "'cmake' is required"), (("cc",), "a C compiler"), (("c++",), "a C++ compiler")],
)
def test_setup_stops_at_once_naming_a_missing_tool(
    tmp_path: Path, missing: tuple[str, ...], expected: str
) -> None:
    """bootstrap.sh on a machine without cmake or a compiler names the tool and how to install it."""
    env = dict(
        os.environ, PATH=_bin_without(*missing, tmp=tmp_path / "bin"), VENV=str(tmp_path / "venv")
    )
    env.pop("CC", None)
    env.pop("CXX", None)
    res = subprocess.run(
        ["bash", str(ROOT / "tools/bootstrap.sh")],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert res.returncode != 0
    assert expected in res.stderr and "apt-get install" in res.stderr
    assert not (tmp_path / "venv").exists(), "set-up must stop before creating anything"


@pytest.mark.parametrize(
    "module",
    [
        "balance_estimators.nodes.estimator_node",
        "balance_estimators.gains.cli",
        "balance_estimators.bags.analyze",
        "balance_estimators.gait.campaign",
        "sim_bridge.node",
    ],
)
def test_tool_before_setup_prints_how_to_set_up(tmp_path: Path, module: str) -> None:
    """A node or CLI run by a Python without the set-up explains `make venv`, no traceback."""
    python = shutil.which("python3", path="/usr/bin:/usr/local/bin") or sys.executable
    env = {
        "PATH": "/usr/bin:/bin",
        "PYTHONPATH": str(ROOT),
        "HOME": str(tmp_path),
        "PYTHONNOUSERSITE": "1",
    }
    res = subprocess.run(
        [python, "-S", "-m", module],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert res.returncode == 2, res.stderr
    assert "make venv" in res.stderr and "Traceback" not in res.stderr
