"""``nasmc sweep``, ``monte-carlo``, ``min-rate``, ``robustness-map`` and ``tune``: studies at scale on Dask."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..errors import StudyError
from .common import CONTROLLER_NAMES, add_command


def add_cluster_arguments(parser: argparse.ArgumentParser) -> None:
    """Where the runs go: ``--workers``, ``--scheduler``, ``--json``."""
    parser.add_argument(
        "--workers", type=int, default=None, help="local cluster worker processes (default one per core; 0: no Dask)"
    )
    parser.add_argument(
        "--scheduler", default=None, help="tcp://HOST:PORT of an existing Dask scheduler (default $NASMC_SCHEDULER)"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object; no progress bar")


def _span(text: str, flag: str) -> dict[str, float]:
    """``LOW:HIGH`` as a factor range."""
    try:
        low, high = (float(part) for part in text.split(":"))
    except ValueError:
        raise StudyError(flag, f"{text!r}: give LOW:HIGH, e.g. 0.7:1.3") from None
    return {"low": low, "high": high}


def _add_sweep(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", nargs="?", default=None, help="a study file (.toml or .json); or use the flags below")
    parser.add_argument("--robot", default=None, help="an example name or a URDF path (without a study file)")
    parser.add_argument("--scenario", default=None, help="uncertain (default), nominal or paper")
    parser.add_argument("--duration", type=float, default=None, help="simulated time of each run [s]")
    parser.add_argument("--rate", type=float, default=None, help="base control rate [Hz]")
    parser.add_argument("--controllers", default=None, help=f"comma-separated, from {', '.join(CONTROLLER_NAMES)}")
    parser.add_argument("--mass", default=None, help="plant mass scale range LOW:HIGH (e.g. 0.7:1.3)")
    parser.add_argument("--payload", default=None, help="payload mass range LOW:HIGH [kg]")
    parser.add_argument("--vibration-seeds", action="store_true", help="a vibration seed per sample point")
    parser.add_argument("--samples", type=int, default=None, help="sample points (Latin hypercube; default 16)")
    parser.add_argument("--seed", type=int, default=None, help="study seed (default 0)")
    parser.add_argument("--batch-size", type=int, default=None, help="runs per Dask task (default: automatic)")
    parser.add_argument("--out", default=None, help="study folder (default sweep_ROBOT)")
    parser.add_argument("--resume", default=None, metavar="DIR", help="continue the study in DIR (skips finished runs)")
    parser.add_argument("--force", action="store_true", help="start afresh in a folder holding an earlier study")
    parser.add_argument("--keep-runs", action="store_true", help="also save every run's result (DIR/runs/*.npz)")
    add_cluster_arguments(parser)


def sweep_definition(args: argparse.Namespace) -> Any:
    """The study the sweep's arguments describe (a file with flag overrides, or the flags alone)."""
    from ..studies.study_definition import load_study, parse_study

    overrides: dict[str, Any] = {}
    for key, value in (
        ("robot", args.robot),
        ("scenario", args.scenario),
        ("duration", args.duration),
        ("control_rate", args.rate),
        ("samples", args.samples),
        ("seed", args.seed),
        ("batch_size", args.batch_size),
    ):
        if value is not None:
            overrides[key] = value
    if args.controllers:
        overrides["controllers"] = [name.strip() for name in args.controllers.split(",") if name.strip()]
    factors: dict[str, Any] = {}
    if args.mass:
        factors["mass_scale"] = _span(args.mass, "--mass")
    if args.payload:
        factors["payload_mass"] = _span(args.payload, "--payload")
    if args.vibration_seeds:
        factors["vibration_seed"] = "spawn"
    if args.study is not None:
        if factors:
            raise StudyError("--mass/--payload/--vibration-seeds", "put the factors in the study file, or give no file")
        return load_study(args.study, **overrides)
    if "robot" not in overrides:
        raise StudyError("--robot", "give a study file or --robot (and factors such as --mass 0.7:1.3)")
    overrides.setdefault("sampling", "lhs")
    overrides.setdefault("samples", 16)
    return parse_study({**overrides, "factors": factors})


def _run_sweep(args: argparse.Namespace) -> int:
    from ..studies.study import study

    definition = sweep_definition(args)
    out = args.resume or args.out or f"sweep_{definition.robot.replace('/', '_')}"
    result = study(
        definition,
        out,
        workers=args.workers,
        scheduler=args.scheduler,
        resume=args.resume is not None,
        force=args.force,
        keep_runs=args.keep_runs,
        progress=None if args.json else "auto",
    )
    summary = {"command": "sweep", **result.summary()}
    if args.json:
        print(json.dumps(summary))
        return 0
    print(format_summary(result))
    return 0


def format_summary(result: Any) -> str:
    """A few lines: runs, failures, throughput, the worst error per controller and the files."""
    summary = result.summary()
    lines = [
        f"Study {summary['digest'][:12]} on {summary['robot']} ({summary['scenario']}): {summary['runs']} runs, "
        f"{summary['diverged']} diverged, {summary['failed']} failed",
        f"  this call ran {summary['runs_done']} runs in {summary['seconds']:.1f} s on {summary['workers']} worker(s) "
        f"({summary['scheduler']})",
    ]
    table = result.table
    if len(table) and "err_max_deg" in table:
        lines.append("  max |Δq| over the joints [deg]: median / 95th percentile / worst, per controller")
        for name, group in table.groupby("controller", sort=False):
            errors = group["err_max_deg"].dropna()
            if len(errors):
                lines.append(
                    f"    {name:22s} {errors.median():9.4g} {errors.quantile(0.95):9.4g} {errors.max():9.4g}"
                    f"   ({int((group['status'] != 'ok').sum())} not ok)"
                )
    for path in summary["files"]:
        lines.append(f"  {path}")
    return "\n".join(lines)


def register(commands: argparse._SubParsersAction) -> None:
    """Add this module's commands to ``nasmc``."""
    add_command(
        commands,
        "sweep",
        "run a study (factors over a scenario, grid or sampled) on Dask; one table row per run",
        _add_sweep,
        _run_sweep,
    )
