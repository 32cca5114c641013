"""The 3D 5-link biped gain study of section 6.3 (the withheld section 6.3.1, recomputed).

For each horizontal gain -- Gv, Gω, Gm, Go (Table 5.1 rows x, y; angular gains without
their vertical component, as the thesis notes) -- the biped of Table 6.7 (m = 50 kg,
l = 1 m, hip width 0.2 l, ranges (6.5)) is optimized for:

* unweighted 2-norms on the xy, x and y gains;
* unweighted ∞-norms on the xy gains;
* gain-weighted 2-norms on the xy gains, W_G = diag(9, 1) (6.6) and diag(1, 9) (6.7);
* unweighted 1-norms on the x, y and xy gains;
* input-weighted 2-norms on the xy gains, W_a = 6·diag(1, 1/9, 1/4, 1/4, 1/9, 1) (6.8),

i.e. 10 objectives × 4 gains = 40 optimizations (DE, seeded). Written to ``--out``:

* ``parameters.json`` / ``parameters.csv`` -- every optimized parameter set;
* ``cross_objectives.csv`` -- every objective evaluated at every optimized parameter set
  (rows: parameter sets, columns: objectives), and ``cross_objectives_relative.csv``
  (each column divided by its best value);
* ``ellipses_<gain>.png`` -- Fig. 6.6-style horizontal gain ellipses along one step for the
  design optimized for the unweighted 2-norm of that gain; ``diagrams.png``.

``--quick`` runs a small budget (about a minute on 2 cores).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from balance_estimators.cli_types import int_at_least
from balance_estimators.gains.evaluate import GainWeights, make_objective
from balance_estimators.gains.families import Biped5Spatial
from balance_estimators.gains.optimizer import SerialExecutor, optimize
from balance_estimators.gains.plotting import plot_gain_ellipses, plot_mechanisms

FAMILY = Biped5Spatial()
GAINS = ("Gv", "Gw", "Gm", "Go")
W_XY = np.diag([9.0, 1.0])  # (6.6) frontal (x) bias
W_xY = np.diag([1.0, 9.0])  # (6.7) sagittal (y) bias
W_A = 6.0 * np.diag([1, 1 / 9, 1 / 4, 1 / 4, 1 / 9, 1])  # (6.8) hips over knees


@dataclass(frozen=True)
class Objective:
    """One objective of the study: directions, norm and weights."""

    key: str
    directions: str
    norm: str
    output: np.ndarray | None = None
    input: np.ndarray | None = None


OBJECTIVES = (
    Objective("2-xy", "xy", "2"),
    Objective("2-x", "x", "2"),
    Objective("2-y", "y", "2"),
    Objective("inf-xy", "xy", "inf"),
    Objective("2-xy-WXy", "xy", "2", output=W_XY),
    Objective("2-xy-WxY", "xy", "2", output=W_xY),
    Objective("1-x", "x", "1"),
    Objective("1-y", "y", "1"),
    Objective("1-xy", "xy", "1"),
    Objective("2-xy-Wa", "xy", "2", input=W_A),
)


def _label(gain: str, obj: Objective) -> str:
    return f"{gain}:{obj.key}"


def _write_atomic(path: Path, write: Callable[[Any], None]) -> None:
    """Write ``path`` through a temporary file and a rename: a reader (or an interrupted
    run) sees the previous complete file or the new one, never half of one."""
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as fh:
        write(fh)
    os.replace(tmp, path)


def _write_parameters(
    out: Path, meta: dict[str, Any], runs: list[dict[str, Any]], failed: list[dict[str, Any]]
) -> None:
    """parameters.json / parameters.csv of the optimizations finished so far (rewritten after
    each one); ``failed`` (label, error) goes into parameters.json only when not empty."""
    doc: dict[str, Any] = {"study": meta, "runs": runs}
    if failed:
        doc["failed"] = failed
    _write_atomic(out / "parameters.json", lambda fh: fh.write(json.dumps(doc, indent=2)))

    def write_csv(fh: Any) -> None:
        w = csv.writer(fh)
        w.writerow(["label", "objective", *FAMILY.parameter_names])
        for r in runs:
            w.writerow([r["label"], f"{r['objective']:.6g}",
                        *(f"{v:.4f}" for v in r["parameters"].values())])  # fmt: skip

    _write_atomic(out / "parameters.csv", write_csv)


def _executor(args: argparse.Namespace) -> tuple[Executor, Any]:
    if args.dask:
        from distributed import Client, LocalCluster

        client = (
            Client(LocalCluster(n_workers=args.workers, processes=True, threads_per_worker=1))
            if args.dask == "local"
            else Client(args.dask)
        )
        return client.get_executor(), client
    if args.workers <= 0:
        return SerialExecutor(), None
    return ProcessPoolExecutor(max_workers=args.workers), None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the study; 0, or 1 when an optimization failed (130 when interrupted). The
    finished optimizations are in parameters.json / .csv either way (written after each)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="small budget")
    parser.add_argument("--out", default="out/gain_study_3d5link", help="output directory")
    parser.add_argument("--workers", type=int_at_least(0), default=2,
                        help="processes (0: inline)")  # fmt: skip
    parser.add_argument("--dask", help='"local" or a scheduler address')
    parser.add_argument("--seed", type=int_at_least(0), default=0)
    parser.add_argument("--poses", type=int_at_least(1), default=None,
                        help="number of LHS key poses")  # fmt: skip
    parser.add_argument("--generations", type=int_at_least(1), default=None)
    parser.add_argument("--population", type=int_at_least(5), default=None,
                        help="DE candidates per generation (at least 5)")  # fmt: skip
    parser.add_argument("--no-polish", action="store_true", help="skip the L-BFGS-B polish")
    parser.add_argument("--no-corner-seeding", action="store_true",
                        help="do not seed DE with the best bound corners")  # fmt: skip
    args = parser.parse_args(argv)
    n_poses = args.poses if args.poses is not None else (128 if args.quick else 512)
    generations = args.generations if args.generations is not None else (15 if args.quick else 150)
    population = args.population if args.population is not None else (20 if args.quick else 50)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    poses = FAMILY.key_poses("lhs", n_poses, seed=args.seed)
    meta = {"family": FAMILY.name, "key_poses": n_poses, "generations": generations,
            "population": population, "seed": args.seed}  # fmt: skip

    executor, client = _executor(args)
    runs: list[dict[str, Any]] = []
    failed: list[dict[str, Any]] = []
    combos = [(g, o) for g in GAINS for o in OBJECTIVES]
    interrupted = False
    try:
        for gain, obj in tqdm(combos, desc="3D 5-link study", unit="opt"):
            t0 = time.perf_counter()
            try:
                res = optimize(FAMILY, None, poses, f"{gain}:{obj.directions}", obj.norm,
                               GainWeights(obj.output, obj.input), "mean",
                               "differential_evolution", args.seed, generations, population,
                               executor, polish=not args.no_polish,
                               corner_seeding=not args.no_corner_seeding)  # fmt: skip
            except Exception as exc:  # reported, the study goes on
                error = f"{type(exc).__name__}: {exc}"
                failed.append({"label": _label(gain, obj), "error": error})
                tqdm.write(f"{_label(gain, obj)} failed: {error}", file=sys.stderr)
                _write_parameters(out, meta, runs, failed)
                continue
            runs.append({
                "label": _label(gain, obj),
                "gain": f"{gain}:{obj.directions}",
                "norm": obj.norm,
                "output_weights": None if obj.output is None else np.diag(obj.output).tolist(),
                "input_weights": None if obj.input is None else np.diag(obj.input).tolist(),
                "objective": res.objective,
                "parameters": dict(zip(FAMILY.parameter_names, res.parameters.tolist(),
                                       strict=True)),
                "generations": res.generations,
                "evaluations": res.evaluations,
                "seconds": round(time.perf_counter() - t0, 2),
                "message": res.message,
            })  # fmt: skip
            _write_parameters(out, meta, runs, failed)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        executor.shutdown(wait=True)
        if client is not None:
            client.close()
    if interrupted:
        print(f"interrupted: {len(runs)} of {len(combos)} optimized designs written to "
              f"{out / 'parameters.json'}", file=sys.stderr)  # fmt: skip
        return 130
    if runs:
        _cross_table_and_figures(out, poses, runs)
    if failed:
        print(f"{len(failed)} of {len(combos)} optimizations failed "
              f"({', '.join(f['label'] for f in failed)}); the other {len(runs)} are in "
              f"{out / 'parameters.json'}", file=sys.stderr)  # fmt: skip
        return 1
    return 0


def _cross_table_and_figures(out: Path, poses: np.ndarray, runs: list[dict[str, Any]]) -> None:
    """cross_objectives*.csv over the optimized designs; the ellipses and diagrams of the
    gains whose 2-xy design was optimized."""
    # every objective at every optimized parameter set
    objectives = {
        _label(g, o): make_objective(
            FAMILY, poses, f"{g}:{o.directions}", o.norm, GainWeights(o.output, o.input)
        )
        for g in GAINS
        for o in OBJECTIVES
    }
    designs = {r["label"]: np.array(list(r["parameters"].values())) for r in runs}
    table = np.array([[objectives[c](x) for c in objectives] for x in designs.values()])
    best = table.max(axis=0)
    for name, data in (("cross_objectives.csv", table), ("cross_objectives_relative.csv",
                                                          table / best)):  # fmt: skip
        with (out / name).open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["parameters \\ objective", *objectives])
            for label, row in zip(designs, data, strict=True):
                w.writerow([label, *(f"{v:.5g}" for v in row)])

    step = FAMILY.step_poses(9)
    drawn = [g for g in GAINS if f"{g}:2-xy" in designs]
    for gain in drawn:
        x = designs[f"{gain}:2-xy"]
        plot_gain_ellipses(FAMILY, x, step, out / f"ellipses_{gain}.png",
                           title=f"design optimized for ‖{gain}:xy‖₂ (one step)")  # fmt: skip
    if drawn:
        plot_mechanisms(FAMILY, [designs[f"{g}:2-xy"] for g in drawn],
                        [f"{g}:2-xy" for g in drawn], out / "diagrams.png")  # fmt: skip
    print(f"wrote {len(runs)} optimized designs and a {table.shape[0]}x{table.shape[1]} "
          f"objective table to {out}")  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
