"""Per-step cost of the lockstep Simulation API against raw ``mujoco.mj_step`` (the floor).

Measured in the same run, trials interleaved so machine load hits all variants alike:

* raw: ``mujoco.mj_step(model, data)`` on the same biped model, standing, servos holding;
* api step: ``Simulation.step()`` (contacts computed lazily, not requested);
* api step+contacts: ``Simulation.step()`` then ``Simulation.contacts()`` every step
  (per-foot wrench and COP extraction, what a 1 kHz publisher needs);
* api step+state: ``step()`` then ``state()`` (base, joints and contacts) every step;
* contacts() alone: the extraction on an already stepped state (cache dropped each call).

Figures are medians over trials of the mean per-step time; speed ratio = raw / variant
(target ≥ 0.5 for step+contacts). Usage: ``python benchmarks/bench_sim.py [--quick]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import mujoco  # noqa: E402

from sim_bridge.sim import Simulation  # noqa: E402

__all__ = ["main"]


def _per_step(fn: Callable[[], None], steps: int) -> float:
    """Mean wall time of one call of ``fn`` over ``steps`` calls, µs."""
    t0 = time.perf_counter()
    for _ in range(steps):
        fn()
    return (time.perf_counter() - t0) / steps * 1e6


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print the figures; returns 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short run (fewer, shorter trials)")
    ap.add_argument("--model", default="biped", help="bundled model name (default biped)")
    args = ap.parse_args(argv)
    trials, steps = (5, 500) if args.quick else (15, 2000)

    raw_sim = Simulation(args.model)  # same compiled model (servo parameters) as the API
    raw_model, raw_data = raw_sim.model, raw_sim.data
    sims = {k: Simulation(args.model) for k in ("step", "contacts", "state")}

    def raw() -> None:
        mujoco.mj_step(raw_model, raw_data)

    def api_step() -> None:
        sims["step"].step()

    def api_contacts() -> None:
        s = sims["contacts"]
        s.step()
        s.contacts()

    def api_state() -> None:
        s = sims["state"]
        s.step()
        s.state()

    def extract_only() -> None:
        s = sims["contacts"]
        s._contacts_at = -1  # drop the per-step cache so the extraction runs again
        s.contacts()

    variants: dict[str, Callable[[], None]] = {
        "raw mj_step": raw,
        "api step": api_step,
        "api step+contacts": api_contacts,
        "api step+state": api_state,
        "contacts() alone": extract_only,
    }
    results: dict[str, list[float]] = {k: [] for k in variants}
    for fn in variants.values():  # warm-up
        _per_step(fn, 200)
    for _ in range(trials):
        for name, fn in variants.items():
            results[name].append(_per_step(fn, steps))
    floor = statistics.median(results["raw mj_step"])
    ncon = sims["contacts"].data.ncon
    print(
        f"model {args.model}: nv {raw_model.nv}, {ncon} contacts, {trials} trials x {steps} steps"
    )
    print(f"{'variant':<20} {'median us/step':>15} {'speed vs raw':>13}")
    for name, vals in results.items():
        med = statistics.median(vals)
        print(f"{name:<20} {med:15.2f} {floor / med:13.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
