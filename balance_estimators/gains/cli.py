"""``balance-gains``: evaluate, optimize and plot generalized gains from the command line.

Examples::

    balance-gains families
    balance-gains evaluate --family ip2 --parameters 0.1,1,1,1 --gain Gv --grid 9
    balance-gains optimize --family biped5_3d --gain Go:xy --generations 50 --workers 2
    balance-gains optimize --family biped5_3d --gain Go:xy --dask local --out best.json
    balance-gains plot diagram --family ip2 --parameters 0.1,1,1,1 --out ip2.png
    balance-gains plot ellipses --family biped5_3d --out ellipses.png

Errors in the input (any :class:`~balance_estimators.errors.BalanceError`: a bad family,
design, bound, seed, pose or model file) are reported as one line on stderr with exit
status 2, an unwritable ``--out`` (``OSError``) likewise with status 1 -- never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from balance_estimators.errors import BalanceError, GainError
from balance_estimators.gains.evaluate import GainWeights, evaluate
from balance_estimators.gains.families import FAMILIES, Family, get_family
from balance_estimators.gains.generalized import GAIN_NAMES
from balance_estimators.gains.objectives import AGGREGATES, NORMS
from balance_estimators.gains.optimizer import METHODS, GenerationReport, SerialExecutor, optimize

__all__ = ["main"]

FloatArray = NDArray[np.float64]


def _floats(text: str | None, field: str) -> FloatArray | None:
    if text is None or text == "":
        return None
    try:
        return np.array([float(v) for v in text.replace(";", ",").split(",") if v.strip()])
    except ValueError:
        raise GainError(f'{field}: expected comma-separated numbers, got "{text}"') from None


def _family(args: argparse.Namespace) -> Family:
    if args.model:
        from balance_estimators.gains.pinocchio_family import PinocchioFamily

        if not args.contact_frame:
            raise GainError("contact_frame: --model needs --contact-frame (the stance sole)")
        return PinocchioFamily.from_mjcf(args.model, args.contact_frame)
    return get_family(args.family)


def _load_poses(path: str) -> FloatArray:
    p = Path(path)
    if not p.is_file():
        raise GainError(f'poses: file "{p}" does not exist')
    try:
        if p.suffix == ".npy":
            return np.asarray(np.load(p), dtype=np.float64)
        if p.suffix == ".json":
            return np.asarray(json.loads(p.read_text()), dtype=np.float64)
        return np.atleast_2d(np.loadtxt(p, delimiter=",", dtype=np.float64))
    except (ValueError, OSError) as exc:
        raise GainError(f'poses: cannot read "{p}": {exc}') from None


def _poses(args: argparse.Namespace, fam: Family) -> FloatArray | None:
    if args.poses:
        return _load_poses(args.poses)
    if args.grid:
        return fam.key_poses("grid", args.grid)
    if args.lhs:
        return fam.key_poses("lhs", args.lhs, seed=args.pose_seed)
    return None


def _weights(args: argparse.Namespace) -> GainWeights:
    return GainWeights(
        output=_floats(args.output_weights, "output_weights"),
        input=_floats(args.input_weights, "input_weights"),
    )


def _bounds(text: str | None, fam: Family) -> FloatArray | None:
    if not text:
        return None
    pairs = []
    for item in text.split(","):
        lo, sep, hi = item.partition(":")
        if not sep:
            raise GainError(f'bounds: expected "min:max" pairs separated by commas, got "{item}"')
        try:
            pairs.append((float(lo), float(hi)))
        except ValueError:
            raise GainError(f'bounds: expected numbers in "{item}"') from None
    return np.array(pairs)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--family", default="biped5_3d", help=f"one of {', '.join(FAMILIES)}")
    p.add_argument("--model", help="MJCF robot (free flyer) instead of a built-in family")
    p.add_argument("--contact-frame", help="stance sole frame of --model")
    p.add_argument("--poses", help="key poses file (.csv, .npy, .json), one pose per row")
    p.add_argument("--grid", type=int, help="uniform grid with N values per pose joint")
    p.add_argument("--lhs", type=int, help="N Latin-hypercube key poses")
    p.add_argument("--pose-seed", type=int, default=0, help="seed of --lhs")
    p.add_argument("--gain", default="Go", help=f"{', '.join(GAIN_NAMES)}; suffix :x :y :xy …")
    p.add_argument("--norm", default="2", choices=NORMS)
    p.add_argument("--output-weights", help="W_G: diagonal or row-major entries (eq. 5.30)")
    p.add_argument("--input-weights", help="W_a: diagonal or row-major entries (eq. 5.30)")
    p.add_argument("--aggregate", default="mean", choices=AGGREGATES)
    p.add_argument("--out", help="write the result as JSON")


def _write(path: str | None, payload: dict[str, Any]) -> None:
    text = json.dumps(payload, indent=2)
    if path:
        Path(path).write_text(text + "\n")
    else:
        print(text)


def _cmd_families(_: argparse.Namespace) -> int:
    for name, cls in FAMILIES.items():
        fam = cls()
        print(f"{name:10s} {fam.description}")
        print(f"{'':10s} parameters: {', '.join(fam.parameter_names)}")
        print(f"{'':10s} poses: {', '.join(fam.pose_names)}")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    fam = _family(args)
    res = evaluate(fam, _floats(args.parameters, "parameters"), _poses(args, fam), args.gain,
                   args.norm, _weights(args), args.aggregate)  # fmt: skip
    payload = {
        "family": res.family,
        "parameters": dict(zip(fam.parameter_names, res.parameters.tolist(), strict=True)),
        "gain": res.gain,
        "norm": res.norm,
        "aggregate": res.aggregate,
        "objective": res.objective,
        "n_poses": int(res.per_pose.size),
        "singular_poses": int(np.sum(res.singular)),
    }
    if args.full:
        payload["per_pose"] = res.per_pose.tolist()
        payload["gains"] = res.gains.tolist()
    _write(args.out, payload)
    return 0


def _executor(args: argparse.Namespace) -> tuple[Executor, Callable[[], None]]:
    """The evaluation executor for ``--workers``/``--dask`` and what closes it afterwards
    (the executor, the Dask client and a LocalCluster this run started)."""
    if args.dask:
        from distributed import Client, LocalCluster

        if args.dask == "local":
            cluster = LocalCluster(n_workers=max(1, args.workers), processes=True,
                                   threads_per_worker=1)  # fmt: skip
            client = Client(cluster)
        else:
            cluster, client = None, Client(args.dask)
        executor = client.get_executor()

        def close() -> None:
            executor.shutdown(wait=True)
            client.close()
            if cluster is not None:
                cluster.close()

        return executor, close
    pool: Executor = SerialExecutor() if args.workers <= 0 else ProcessPoolExecutor(args.workers)
    return pool, lambda: pool.shutdown(wait=True)


def _cmd_optimize(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    fam = _family(args)
    poses = _poses(args, fam)
    bounds = _bounds(args.bounds, fam)
    executor, close = _executor(args)
    bar = tqdm(total=args.generations, desc=f"{fam.name} {args.gain}", unit="gen",
               disable=args.quiet)  # fmt: skip

    def on_generation(rep: GenerationReport) -> bool:
        bar.update(1)
        bar.set_postfix(best=f"{rep.best_objective:.6g}", evals=rep.evaluations)
        return False

    try:
        res = optimize(fam, bounds, poses, args.gain, args.norm, _weights(args), args.aggregate,
                       args.method, args.seed, args.generations, args.population, executor,
                       on_generation, polish=not args.no_polish)  # fmt: skip
    finally:
        bar.close()
        close()
    _write(args.out, {
        "family": fam.name,
        "gain": args.gain,
        "norm": args.norm,
        "method": res.method,
        "seed": res.seed,
        "objective": res.objective,
        "parameters": dict(zip(fam.parameter_names, res.parameters.tolist(), strict=True)),
        "derived": fam.derived(res.parameters),
        "generations": res.generations,
        "evaluations": res.evaluations,
        "canceled": res.canceled,
        "message": res.message,
    })  # fmt: skip
    return 0


def _cmd_plot(args: argparse.Namespace) -> int:
    from balance_estimators.gains.plotting import plot_gain_ellipses, plot_mechanisms

    fam = _family(args)
    designs = [fam.check_parameters(_floats(p, "parameters")) for p in (args.parameters or [""])]
    labels = (
        args.labels.split(",") if args.labels else [f"design {i + 1}" for i in range(len(designs))]
    )
    if len(labels) != len(designs):
        raise GainError("labels: expected one label per --parameters")
    if args.kind == "diagram":
        out = plot_mechanisms(fam, designs, labels, args.out)
    else:
        poses = _poses(args, fam)
        if poses is None:
            step = getattr(fam, "step_poses", None)
            poses = (
                step(9) if callable(step) and fam.name == "biped5_3d" else fam.default_poses()[:9]
            )
        default = ("Gl", "Gl_iota") if fam.planar else ("Gv:xy", "Gw:xy", "Gm:xy", "Go:xy")
        gains = tuple(args.gain.split(",")) if args.gain else default
        out = plot_gain_ellipses(fam, designs[0], fam.check_poses(poses), args.out, gains,
                                 title=labels[0])  # fmt: skip
    print(out)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``balance-gains``."""
    parser = argparse.ArgumentParser(prog="balance-gains", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("families", help="list the built-in mechanism families")
    ev = sub.add_parser("evaluate", help="gain objective of one design")
    _common(ev)
    ev.add_argument("--parameters", help="comma-separated design (default: nominal)")
    ev.add_argument("--full", action="store_true", help="include per-pose objectives and gains")
    op = sub.add_parser("optimize", help="optimize a design (eq. 5.19)")
    _common(op)
    op.add_argument("--bounds", help='"min:max" per parameter, comma separated')
    op.add_argument("--method", default="differential_evolution", choices=METHODS)
    op.add_argument("--seed", type=int, default=0)
    op.add_argument("--generations", type=int, default=100)
    op.add_argument("--population", type=int, default=None)
    op.add_argument("--workers", type=int, default=2, help="processes (0: run inline)")
    op.add_argument("--dask", help='"local" for a LocalCluster, or a scheduler address')
    op.add_argument("--no-polish", action="store_true")
    op.add_argument("--quiet", action="store_true", help="no progress bar")
    pl = sub.add_parser("plot", help="mechanism diagrams or gain ellipses (PNG)")
    pl.add_argument("kind", choices=("diagram", "ellipses"))
    _common(pl)
    pl.set_defaults(gain="")
    pl.add_argument("--parameters", action="append", help="a design (repeat for several)")
    pl.add_argument("--labels", help="comma-separated labels, one per design")
    pl.set_defaults(out="gains.png")
    return parser


def _one_line(exc: BaseException) -> str:
    """An error message on one line (parser messages may span several)."""
    return "; ".join(line.strip() for line in str(exc).splitlines() if line.strip())


def main(argv: Sequence[str] | None = None) -> int:
    """Console-script entry point of ``balance-gains``."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handlers = {"families": _cmd_families, "evaluate": _cmd_evaluate,
                "optimize": _cmd_optimize, "plot": _cmd_plot}  # fmt: skip
    try:
        return handlers[args.command](args)
    except BalanceError as exc:
        print(f"balance-gains: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"balance-gains: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("balance-gains: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
