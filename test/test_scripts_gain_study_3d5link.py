"""scripts/gain_study_3d5link.py: finished optimizations survive a failed one or an
interrupt; bad arguments are argparse errors."""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
from script_module import load_script

TINY = ["--workers", "0", "--poses", "8", "--generations", "1", "--population", "5",
        "--no-polish", "--no-corner-seeding"]  # fmt: skip


@pytest.fixture(scope="module")
def study() -> ModuleType:
    return load_script("gain_study_3d5link")


def _main(study: ModuleType, monkeypatch: pytest.MonkeyPatch, *args: str) -> Any:
    """main() with ``args`` as the command line."""
    monkeypatch.setattr(sys, "argv", ["gain_study_3d5link.py", *args])
    return study.main()


def _fail_at(
    study: ModuleType, monkeypatch: pytest.MonkeyPatch, n: int, exc: BaseException
) -> None:
    """Make the n-th optimization raise ``exc`` (the per-run function, ``optimize``, is
    monkeypatched; the others are real)."""
    real, calls = study.optimize, [0]

    def optimize(*args: Any, **kwargs: Any) -> Any:
        calls[0] += 1
        if calls[0] == n:
            raise exc
        return real(*args, **kwargs)

    monkeypatch.setattr(study, "optimize", optimize)


def test_a_failed_optimization_is_reported_and_the_others_written(
    study: ModuleType,
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The 3rd of the 40 optimizations (Gv:2-y) raises: the other 39 are optimized and
    written (parameters.json / .csv, a 39x40 objective table, all figures: Gv:2-xy is
    there), parameters.json lists the failed one with its error, exit 1 (the study used to
    raise and write nothing)."""
    _fail_at(study, monkeypatch, 3, RuntimeError("simulated failure in optimization 3"))
    rc = _main(study, monkeypatch, "--out", str(tmp_path), *TINY)
    err = capsys.readouterr().err
    assert rc == 1
    doc = json.loads((tmp_path / "parameters.json").read_text())
    assert len(doc["runs"]) == 39 and "Gv:2-y" not in [r["label"] for r in doc["runs"]]
    assert doc["failed"] == [
        {"label": "Gv:2-y", "error": "RuntimeError: simulated failure in optimization 3"}
    ]
    with (tmp_path / "parameters.csv").open() as fh:
        assert len(list(csv.reader(fh))) == 40
    with (tmp_path / "cross_objectives.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert len(rows) == 40 and len(rows[0]) == 41
    assert all((tmp_path / f"ellipses_{g}.png").exists() for g in ("Gv", "Gw", "Gm", "Go"))
    assert "1 of 40 optimizations failed (Gv:2-y)" in err


def test_an_interrupt_keeps_the_finished_optimizations(
    study: ModuleType,
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Ctrl-C during the 3rd optimization (a KeyboardInterrupt from the monkeypatched
    ``optimize``): the first two designs are in parameters.json / .csv, no temporary file is
    left, exit 130 (all was lost before)."""
    _fail_at(study, monkeypatch, 3, KeyboardInterrupt())
    rc = _main(study, monkeypatch, "--out", str(tmp_path), *TINY)
    assert rc == 130
    doc = json.loads((tmp_path / "parameters.json").read_text())
    assert [r["label"] for r in doc["runs"]] == ["Gv:2-xy", "Gv:2-x"]
    assert "failed" not in doc
    with (tmp_path / "parameters.csv").open() as fh:
        assert [row[0] for row in csv.reader(fh)] == ["label", "Gv:2-xy", "Gv:2-x"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["parameters.csv", "parameters.json"]
    assert "interrupted: 2 of 40" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--poses", "-3"], "argument --poses: expected an integer >= 1"),
        (["--poses", "0"], "argument --poses: expected an integer >= 1"),
        (["--seed", "-1"], "argument --seed: expected an integer >= 0"),
        (["--generations", "-2"], "argument --generations: expected an integer >= 1"),
        (["--generations", "0"], "argument --generations: expected an integer >= 1"),
        (["--population", "1"], "argument --population: expected an integer >= 5"),
        (["--workers", "-1"], "argument --workers: expected an integer >= 0"),
    ],
)
def test_bad_arguments_are_argparse_errors(
    study: ModuleType,
    monkeypatch: pytest.MonkeyPatch,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    args: list[str],
    message: str,
) -> None:
    """Exit 2 with one argparse message, nothing written (these used to be GainError or
    ValueError tracebacks, and --poses 0 / --generations 0 silently ran the default)."""
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        _main(study, monkeypatch, "--out", str(out), *TINY, *args)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not out.exists()
