"""Commands about the model: ``nasmc check-skew`` and ``nasmc examples``."""

from __future__ import annotations

import argparse

from ..model.catalog import EXAMPLES, examples, resolve_robot
from ..model.skew import check_skew_symmetry
from .common import add_command, json_report


def _add_check_skew(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("robot", help=f"an example name ({', '.join(examples())}) or a URDF path")
    parser.add_argument("--samples", type=int, default=50, help="random states to check (default 50)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random states (default 0)")
    parser.add_argument("--tolerance", type=float, default=1e-6, help="relative tolerance (default 1e-6)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def _run_check_skew(args: argparse.Namespace) -> int:
    robot = resolve_robot(args.robot)
    report = check_skew_symmetry(robot, samples=args.samples, seed=args.seed, tolerance=args.tolerance)
    if args.json:
        print(json_report(args, robot.name, None, seed=args.seed, **report.to_dict()))
    else:
        verdict = "holds" if report.ok else "DOES NOT hold"
        print(f"Property 1 (Ṁ − 2C skew-symmetric) {verdict} for {robot.name} ({robot.ndof} DOF)")
        print(f"  samples:                               {report.samples} (seed {args.seed})")
        print(f"  worst ‖N + Nᵀ‖ / (‖Ṁ‖ + 2‖C‖ + floor): {report.max_rel_error:.3e} (tolerance {report.tolerance:.0e})")
        print(f"  worst |xᵀ(Ṁ − 2C)x|, ‖x‖ = 1:           {report.max_quadratic_form:.3e} N·m·s")
        print("  Ṁ from central finite differences of M(q) along dq; C from Pinocchio.")
    return 0 if report.ok else 1


def _add_examples(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the names as JSON")


def _run_examples(args: argparse.Namespace) -> int:
    if args.json:
        described = {name: EXAMPLES[name].description for name in examples()}
        print(json_report(args, None, None, examples=examples(), descriptions=described))
    else:
        for name in examples():
            print(f"{name:10s} {EXAMPLES[name].description}")
    return 0


def register(commands: argparse._SubParsersAction) -> None:
    """Add this module's commands to ``nasmc``."""
    add_command(
        commands, "check-skew", "check Property 1 (Ṁ − 2C skew-symmetric) numerically", _add_check_skew, _run_check_skew
    )
    add_command(
        commands,
        "examples",
        "list the example robots",
        _add_examples,
        _run_examples,
    )
