"""The balance-gains command line: evaluate, optimize, plot; clear errors on bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from balance_estimators.gains.cli import main


def test_evaluate_prints_json(capsys: pytest.CaptureFixture[str]) -> None:
    """evaluate prints the objective of a design as JSON."""
    assert main(["evaluate", "--family", "ip2", "--parameters", "0.1,1,1,1", "--gain", "Gv",
                 "--grid", "5"]) == 0  # fmt: skip
    out = json.loads(capsys.readouterr().out)
    assert out["family"] == "ip2" and out["objective"] > 0 and out["n_poses"] == 25


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["evaluate", "--family", "hexapod"], "family"),
        (["evaluate", "--family", "ip2", "--parameters", "0.1,x"], "parameters"),
        (["evaluate", "--family", "biped5_3d", "--gain", "Go:xy", "--output-weights", "1,-1"],
         "output_weights"),
        (["optimize", "--family", "ip2", "--bounds", "0.9:0.1,0.1:1,0.1:1,0.1:1", "--workers",
          "0", "--quiet"], "bounds"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_error(
    argv: list[str], field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Bad input exits with status 2 and a one-line message naming the field."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert field in err and "Traceback" not in err and err.count("\n") == 1


def test_optimize_writes_result(tmp_path: Path) -> None:
    """optimize writes the best design as JSON (inline executor, small budget)."""
    out = tmp_path / "best.json"
    argv = ["optimize", "--family", "ip2", "--gain", "Gv", "--grid", "5", "--generations", "5",
            "--population", "8", "--workers", "0", "--quiet", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    res = json.loads(out.read_text())
    assert res["generations"] == 5 and set(res["parameters"]) == {"m1/m", "c1/l1", "l1", "l2"}


def test_plots_write_png(tmp_path: Path) -> None:
    """plot diagram and plot ellipses write PNG files."""
    d = tmp_path / "d.png"
    e = tmp_path / "e.png"
    assert main(["plot", "diagram", "--family", "biped5_2d", "--out", str(d)]) == 0
    assert main(["plot", "ellipses", "--family", "biped5_3d", "--out", str(e)]) == 0
    assert d.read_bytes()[:4] == b"\x89PNG" and e.read_bytes()[:4] == b"\x89PNG"


def test_evaluate_project_robot_model(capsys: pytest.CaptureFixture[str]) -> None:
    """--model evaluates a robot description (free flyer) standing on --contact-frame."""
    model = Path(__file__).resolve().parents[2] / "sim_bridge" / "models" / "biped.xml"
    if not model.is_file():
        pytest.skip("biped.xml not committed")
    argv = ["evaluate", "--model", str(model), "--contact-frame", "left_sole", "--gain", "Go:xy"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["objective"] > 0


_README = Path(__file__).resolve().parents[2] / "README.md"
_IP3_INFEASIBLE = "0.5:0.8,0.1:1,0.1:1,0.5:0.8,0.1:1,0.1:1,0.1:1"


@pytest.mark.parametrize(
    ("argv", "field"),
    [
        (["evaluate", "--family", "ip2", "--parameters", "1.2,1,1,1"], "m1/m"),
        (["evaluate", "--family", "ip2", "--parameters", "0.5,1,1,0", "--gain", "Go"], "l2"),
        (["optimize", "--family", "ip2", "--seed", "-1", "--workers", "0", "--quiet"], "seed"),
        (["optimize", "--family", "ip3", "--bounds", _IP3_INFEASIBLE, "--workers", "0",
          "--quiet"], "m3/m"),
        (["evaluate", "--model", str(_README), "--contact-frame", "right_sole"], "model"),
    ],
)  # fmt: skip
def test_design_seed_and_model_errors_are_one_line(
    argv: list[str], field: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Unphysical designs, bad seeds, infeasible boxes and a file that is not MJCF exit
    with status 2 and one line naming the field (they were tracebacks: ValueError,
    LinAlgError, the MJCF parser's RuntimeError) -- or silent numbers."""
    if not _README.is_file():
        pytest.skip("README.md not committed")
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("balance-gains: error: ") and field in err
    assert "Traceback" not in err and err.count("\n") == 1


def test_unwritable_out_is_one_line_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """An --out in a missing directory exits with status 1 and one line, no traceback."""
    out = tmp_path / "missing" / "r.json"
    assert main(["evaluate", "--family", "ip2", "--grid", "3", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert str(out) in err and "Traceback" not in err and err.count("\n") == 1


def test_optimize_on_a_local_dask_cluster_closes_it(tmp_path: Path) -> None:
    """--dask local: the run goes through a LocalCluster this command starts, and closes it
    (before, only the client was closed and the cluster's worker processes lived on)."""
    from distributed.deploy.spec import SpecCluster

    before = {id(c) for c in SpecCluster._instances}
    out = tmp_path / "best.json"
    argv = ["optimize", "--family", "ip2", "--gain", "Gv", "--grid", "3", "--generations", "2",
            "--population", "6", "--workers", "1", "--dask", "local", "--no-polish", "--quiet",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    assert json.loads(out.read_text())["generations"] >= 1
    started = [c for c in SpecCluster._instances if id(c) not in before]
    assert all(c.status.name == "closed" for c in started)  # (a closed one may be collected)
