"""Smoke test of scripts/gain_study_3d5link.py on a tiny budget (inline executor)."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_study_writes_parameters_table_and_figures(tmp_path: Path) -> None:
    """The 3D 5-link study writes 40 designs, a 40x40 objective table and the figures."""
    cmd = [sys.executable, str(ROOT / "scripts" / "gain_study_3d5link.py"), "--out",
           str(tmp_path), "--workers", "0", "--poses", "16", "--generations", "2",
           "--population", "5", "--no-polish", "--no-corner-seeding"]  # fmt: skip
    subprocess.run(cmd, check=True, cwd=ROOT, capture_output=True, timeout=300)
    runs = json.loads((tmp_path / "parameters.json").read_text())["runs"]
    assert len(runs) == 40
    with (tmp_path / "cross_objectives.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert len(rows) == 41 and len(rows[0]) == 41
    for gain in ("Gv", "Gw", "Gm", "Go"):
        assert (tmp_path / f"ellipses_{gain}.png").stat().st_size > 0
    assert (tmp_path / "diagrams.png").stat().st_size > 0
