"""scripts/walk_sweep.py: a failing speed costs that speed only; bad arguments are argparse
errors."""

from __future__ import annotations

import multiprocessing
from types import ModuleType
from typing import Any

import pytest
from script_module import load_script


@pytest.fixture(scope="module")
def walk_sweep() -> ModuleType:
    """The script as a module, registered as ``walk_sweep`` (the pool pickles ``walk`` by
    its module name)."""
    return load_script("walk_sweep")


def test_a_failing_speed_is_reported_and_the_others_kept(
    walk_sweep: ModuleType, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Real 0.6 s runs at 0.1 and 0.3 m/s; the run at 0.2 m/s raises (the per-run function,
    balance_estimators.gait.runner.run, is monkeypatched for that speed; the forked pool
    worker inherits the patch). The sweep prints the two finished rows as before, the failed
    speed as "error: ...", the mean over the two, and exits 1 (it used to raise and print no
    row)."""
    if multiprocessing.get_start_method() != "fork":
        pytest.skip("the patch reaches the pool workers only through fork")
    from balance_estimators.gait import runner

    real = runner.run

    def run(sc: Any, *args: Any, **kwargs: Any) -> Any:
        if abs(sc.cmd_vel[0][1] - 0.2) < 1e-9:
            raise RuntimeError("simulated failure at 0.2 m/s")
        return real(sc, *args, **kwargs)

    monkeypatch.setattr(runner, "run", run)
    rc = walk_sweep.main(["--speeds", "0.1,0.2,0.3", "--duration", "0.6", "--workers", "1"])
    out, err = capsys.readouterr()
    assert rc == 1
    assert out.splitlines() == [
        "speed m/s  fell at s  steps  distance m",
        "    0.100         up      0        0.00",
        "    0.200  error: RuntimeError: simulated failure at 0.2 m/s",
        "    0.300         up      0        0.00",
        "mean time to fall 0.60 s over 2 speeds (2 walked the full 0.6 s)",
    ]
    assert "1 of 3 runs failed (speeds 0.2)" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--speeds", "abc"], "argument --speeds: expected comma-separated numbers"),
        (["--speeds", "0.1,nan"], "argument --speeds: expected finite speeds"),
        (["--gait", "{bad"], "argument --gait: invalid JSON"),
        (["--ik", "[1]"], "argument --ik: expected a JSON object"),
        (["--workers", "0"], "argument --workers: expected an integer >= 1"),
        (["--duration", "-1"], "argument --duration: expected a positive number"),
        (["--duration", "0"], "argument --duration: expected a positive number"),
    ],
)
def test_bad_arguments_are_argparse_errors(
    walk_sweep: ModuleType, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    """Exit 2 with one argparse message before any run (these used to be a ValueError or
    JSONDecodeError traceback, or — --duration -1 — a sweep reporting a mean time to fall of
    -1.00 s)."""
    with pytest.raises(SystemExit) as exc:
        walk_sweep.main(["--speeds", "0.1", *args] if args[0] != "--speeds" else args)
    out, err = capsys.readouterr()
    assert exc.value.code == 2
    assert message in err and "Traceback" not in err
    assert out == ""
