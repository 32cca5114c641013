"""scripts/make_sample_bags.py: the targets are all checked before anything is recorded,
a failing scenario costs that scenario only, an unknown scenario is an argparse error."""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
from script_module import load_script


@pytest.fixture(scope="module")
def bags() -> ModuleType:
    return load_script("make_sample_bags")


@pytest.fixture
def tiny(bags: ModuleType, monkeypatch: pytest.MonkeyPatch) -> tuple[str, str]:
    """SCENARIOS replaced by two 0.2 s standing recordings, "tiny_a" before "tiny_b"."""
    scenarios = tuple(bags.Scenario(n, f"{n}: standing 0.2 s.", 0.2) for n in ("tiny_a", "tiny_b"))
    monkeypatch.setattr(bags, "SCENARIOS", scenarios)
    return "tiny_a", "tiny_b"


def _tree(path: Path) -> list[str]:
    return sorted(str(p.relative_to(path)) for p in path.rglob("*"))


def test_an_existing_bag_is_refused_before_anything_is_recorded(
    bags: ModuleType, tiny: tuple[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """tiny_b exists (a bag) and no --force; asked for tiny_b tiny_a: an argparse error
    naming tiny_b, exit 2, and tiny_a — first in SCENARIOS order — not recorded (it used to
    be recorded before the existing tiny_b stopped the run)."""
    (tmp_path / "tiny_b").mkdir()
    (tmp_path / "tiny_b" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    before = _tree(tmp_path)
    with pytest.raises(SystemExit) as exc:
        bags.main(["--out", str(tmp_path), "--only", "tiny_b", "tiny_a"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'tiny_b'} exists; use --force" in err and "Traceback" not in err
    assert _tree(tmp_path) == before


def test_a_non_bag_target_is_refused_before_anything_is_recorded_even_with_force(
    bags: ModuleType, tiny: tuple[str, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """--force: tiny_b is a directory without metadata.yaml: refused (exit 2) before tiny_a
    is recorded, and not deleted."""
    (tmp_path / "tiny_b").mkdir()
    (tmp_path / "tiny_b" / "notes.txt").write_text("mine\n")
    before = _tree(tmp_path)
    with pytest.raises(SystemExit) as exc:
        bags.main(["--out", str(tmp_path), "--force"])
    assert exc.value.code == 2
    assert "exists but is not a bag; not deleting it" in capsys.readouterr().err
    assert _tree(tmp_path) == before


def test_a_failing_scenario_keeps_the_recorded_ones(
    bags: ModuleType,
    tiny: tuple[str, str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """tiny_a is recorded for real; tiny_b's recording (the per-run function, ``record``, is
    monkeypatched for it) fails after writing part of its bag: tiny_a's bag is kept and
    reported, tiny_b's half bag removed, the failure reported, exit 1 (the exception used to
    end the run)."""
    real = bags.record

    def record(scenario: Any, out_dir: Path, *, force: bool = False) -> Path:
        if scenario.name == "tiny_b":
            (out_dir / "tiny_b").mkdir()
            (out_dir / "tiny_b" / "tiny_b_0.mcap").write_bytes(b"\x89MCAP0\r\n")
            raise RuntimeError("simulated recording failure")
        return real(scenario, out_dir, force=force)

    monkeypatch.setattr(bags, "record", record)
    assert bags.main(["--out", str(tmp_path)]) == 1
    out, err = capsys.readouterr()
    assert (tmp_path / "tiny_a" / "metadata.yaml").exists()
    assert not (tmp_path / "tiny_b").exists()
    assert out.startswith(f"{tmp_path / 'tiny_a'}: ") and out.rstrip().endswith(" MB")
    assert "tiny_b: error: RuntimeError: simulated recording failure" in err
    assert "1 of 2 scenarios failed (tiny_b)" in err


def test_an_unknown_scenario_is_an_argparse_error(
    bags: ModuleType, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Exit 2 with the message on stderr, not stdout (it used to be printed and returned)."""
    with pytest.raises(SystemExit) as exc:
        bags.main(["--out", str(tmp_path / "out"), "--only", "no_such_scenario"])
    out, err = capsys.readouterr()
    assert exc.value.code == 2
    assert "error: unknown scenarios ['no_such_scenario']" in err
    assert out == ""
    assert not (tmp_path / "out").exists()
