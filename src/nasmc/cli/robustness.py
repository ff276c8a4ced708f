"""``nasmc robustness``: the paper's law against a real arm's faults."""

from __future__ import annotations

import argparse
import json
import sys

from ..model.catalog import resolve_robot
from .common import add_command


def _add_robustness(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", default="two_link", help="an example name or a URDF path (default two_link)")
    parser.add_argument("--duration", type=float, default=None, help="simulated time of each run [s]")
    parser.add_argument("--long-run", type=float, default=120.0, help="length of the drift check run [s] (120)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def _run_robustness(args: argparse.Namespace) -> int:
    from ..studies import robustness

    show = not args.json and sys.stderr.isatty()
    report = robustness.robustness_report(
        resolve_robot(args.robot),
        duration=args.duration,
        progress=(lambda name: print(f"running: {name} ...", file=sys.stderr)) if show else None,
        long_run=args.long_run,
    )
    print(json.dumps(report) if args.json else robustness.format_report(report))
    return 0


def register(commands: argparse._SubParsersAction) -> None:
    """Add this module's commands to ``nasmc``."""
    add_command(
        commands,
        "robustness",
        "the paper's controller against the faults a real arm has",
        _add_robustness,
        _run_robustness,
    )
