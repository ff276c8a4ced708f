"""The ``nasmc`` command line: thin commands over the public functions.

Every command turns a :class:`nasmc.NasmcError` into one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from .catalog import EXAMPLES, examples, resolve_robot
from .errors import NasmcError, NasmcWarning
from .skew import check_skew_symmetry

if TYPE_CHECKING:
    from .scenarios import Scenario

#: Each command module registers itself here: name -> (help, add_arguments, run).
Command = tuple[str, Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]]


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
        print(json.dumps(report.to_dict()))
    else:
        verdict = "holds" if report.ok else "DOES NOT hold"
        print(f"Property 1 (Ṁ − 2C skew-symmetric) {verdict} for {robot.name} ({robot.ndof} DOF)")
        print(f"  samples:                       {report.samples} (seed {args.seed})")
        print(f"  worst ‖N + Nᵀ‖ / (‖Ṁ‖ + 2‖C‖):   {report.max_rel_error:.3e} (tolerance {report.tolerance:.0e})")
        print(f"  worst |xᵀ(Ṁ − 2C)x|, ‖x‖ = 1:   {report.max_quadratic_form:.3e} N·m·s")
        print("  Ṁ from central finite differences of M(q) along dq; C from Pinocchio.")
    return 0 if report.ok else 1


def _add_examples(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the names as JSON")


def _run_examples(args: argparse.Namespace) -> int:
    if args.json:
        print(json.dumps(examples()))
    else:
        for name in examples():
            print(f"{name:10s} {EXAMPLES[name].description}")
    return 0


def _add_reproduce(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="paper_run", help="folder for the result and figures (default paper_run)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the vibration torque (default 0)")
    parser.add_argument("--no-vibration", action="store_true", help="leave out the vibration torque τ_v")
    parser.add_argument("--duration", type=float, default=None, help="simulated time [s] (default 20, the paper's)")
    parser.add_argument("--force", action="store_true", help="overwrite the files of an earlier run in --out")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of tables")


def _run_reproduce(args: argparse.Namespace) -> int:
    from . import paper

    options = {} if args.duration is None else {"duration": args.duration}
    show = not args.json and sys.stderr.isatty()
    report = paper.reproduce(
        args.out,
        seed=args.seed,
        vibration_on=not args.no_vibration,
        progress=_progress_bar("simulating the paper's study") if show else None,
        force=args.force,
        **options,
    )
    report.pop("result")
    if args.json:
        print(json.dumps(report))
        return 0
    print(paper.format_tables(report))
    print("\nFiles:")
    for path in report["files"]:
        print(f"  {path}")
    print("How each number is computed, and the paper's errata: docs/reproduction.md")
    return 0


def _progress_bar(label: str) -> Callable[[float], None]:
    def show(fraction: float) -> None:
        end = "\n" if fraction >= 1.0 else ""
        print(f"\r{label}: {100 * fraction:5.1f} %", end=end, file=sys.stderr, flush=True)

    return show


def _add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", required=True, help=f"an example name ({', '.join(examples())}) or a URDF path")
    parser.add_argument(
        "--scenario",
        default="uncertain",
        help="uncertain (mass error, payload, vibration; default) or nominal (exact model, no disturbance)",
    )
    parser.add_argument("--derived", action="store_true", help="derive the defaults from the robot, ignoring a preset")
    parser.add_argument("--duration", type=float, default=None, help="simulated time [s] (default: the scenario's)")
    parser.add_argument("--rate", type=float, default=None, help="control rate [Hz] (default: the scenario's)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of tables")


def _scenario(args: argparse.Namespace) -> Scenario:
    from .scenarios import scenario

    robot = resolve_robot(args.robot)
    return scenario(robot, kind=args.scenario, derived=args.derived, duration=args.duration, control_rate=args.rate)


#: The names of nasmc.controllers.CONTROLLERS, without importing the laws to build the parser.
CONTROLLER_NAMES = ("pd_gravity", "computed_torque", "sliding_mode", "slotine_li", "adaptive_sliding_mode")


def _add_run(parser: argparse.ArgumentParser) -> None:
    _add_scenario_arguments(parser)
    parser.add_argument("--controller", required=True, help=f"one of {', '.join(CONTROLLER_NAMES)}")
    parser.add_argument("--out", default=None, help="folder for result.npz and figures (default run_ROBOT_CONTROLLER)")
    parser.add_argument("--force", action="store_true", help="overwrite the files of an earlier run in --out")


def _run_run(args: argparse.Namespace) -> int:
    from .compare import check_run_outputs, format_metrics, run_and_save

    chosen = _scenario(args)
    out = args.out or f"run_{chosen.model.name}_{args.controller}"
    check_run_outputs(chosen, args.controller, out, args.force)  # fails before anything runs
    show = not args.json and sys.stderr.isatty()
    if not args.json:
        print(chosen.describe(), end="\n\n")
    progress = _progress_bar(f"simulating {args.controller}") if show else None
    result, files = run_and_save(chosen, args.controller, out, force=args.force, progress=progress)
    if args.json:
        report = {
            "robot": chosen.model.name,
            "controller": args.controller,
            "scenario": chosen.name,
            "metrics": result.metrics().to_dict(),
            "saturation": result.meta.get("saturation"),
            "files": [str(path) for path in files],
        }
        print(json.dumps(report))
        return 0
    print(format_metrics(result))
    print("\nFiles:")
    for path in files:
        print(f"  {path}")
    return 0


def _add_compare(parser: argparse.ArgumentParser) -> None:
    _add_scenario_arguments(parser)


def _run_compare(args: argparse.Namespace) -> int:
    from .compare import compare

    chosen = _scenario(args)
    show = not args.json and sys.stderr.isatty()
    if not args.json:
        print(chosen.describe(), end="\n\n")
    bars: dict[str, Callable[[float], None]] = {}

    def progress(name: str, fraction: float) -> None:
        bars.setdefault(name, _progress_bar(f"simulating {name:22s}"))(fraction)

    comparison = compare(chosen, progress=progress if show else None)
    print(comparison.to_json() if args.json else comparison.format_table())
    return 0


def _add_bench(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--duration", type=float, default=20.0, help="simulated time of the whole runs [s] (20)")
    parser.add_argument("--repeat", type=int, default=3, help="repeats of each whole run; medians reported (3)")
    parser.add_argument("--calls", type=int, default=20_000, help="controller calls per measurement (20000)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def _run_bench(args: argparse.Namespace) -> int:
    from . import bench

    show = not args.json and sys.stderr.isatty()
    report = bench.run_benchmarks(
        duration=args.duration,
        repeat=args.repeat,
        calls=args.calls,
        progress=(lambda label: print(f"measuring {label} ...", file=sys.stderr)) if show else None,
    )
    print(json.dumps(report) if args.json else bench.format_report(report))
    return 0


def _add_animate(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("result", help="a result file (.npz) saved by a run")
    parser.add_argument("-o", "--out", default=None, help="the HTML file to write (default: RESULT with .html)")
    parser.add_argument("--fps", type=float, default=30.0, help="frames per second, 1 to 120 (default 30)")
    parser.add_argument("--robot", default=None, help="the robot, if the result's is not found: example name or URDF")
    parser.add_argument("--force", action="store_true", help="overwrite an existing HTML file")
    parser.add_argument("--live", action="store_true", help="serve a live viewer on 127.0.0.1 until Ctrl-C")


def _run_animate(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from . import animation
    from .result import Result

    result = Result.load(args.result)
    options = {"fps": args.fps, "robot": resolve_robot(args.robot) if args.robot else None}
    if args.out is not None or not args.live:
        out = Path(args.out) if args.out is not None else Path(args.result).with_suffix(".html")
        print(animation.animate(result, out, force=args.force, **options))
    if args.live:
        with animation.serve(result, **options) as viewer:
            print(f"live viewer: {viewer.url} (Ctrl-C to stop)", flush=True)
            try:
                while True:
                    time.sleep(3600)
            except KeyboardInterrupt:
                pass
    return 0


def _add_robustness(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--robot", default="two_link", help="an example name or a URDF path (default two_link)")
    parser.add_argument("--duration", type=float, default=None, help="simulated time of each run [s]")
    parser.add_argument("--long-run", type=float, default=120.0, help="length of the drift check run [s] (120)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")


def _run_robustness(args: argparse.Namespace) -> int:
    from . import robustness

    show = not args.json and sys.stderr.isatty()
    report = robustness.robustness_report(
        resolve_robot(args.robot),
        duration=args.duration,
        progress=(lambda name: print(f"running: {name} ...", file=sys.stderr)) if show else None,
        long_run=args.long_run,
    )
    print(json.dumps(report) if args.json else robustness.format_report(report))
    return 0


COMMANDS: dict[str, Command] = {
    "robustness": ("the paper's controller against the faults a real arm has", _add_robustness, _run_robustness),
    "bench": ("time the controller and the simulator against a NumPy port", _add_bench, _run_bench),
    "reproduce": ("run the paper's two-link study and compare with its Tables 2–4", _add_reproduce, _run_reproduce),
    "check-skew": ("check Property 1 (Ṁ − 2C skew-symmetric) numerically", _add_check_skew, _run_check_skew),
    "examples": ("list the example robots", _add_examples, _run_examples),
    "run": ("run one controller on a robot's scenario; save its result and figures", _add_run, _run_run),
    "compare": ("run every controller on the same scenario and tabulate them", _add_compare, _run_compare),
    "animate": ("write a run as one offline HTML 3D animation (meshcat)", _add_animate, _run_animate),
}


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``nasmc`` with every command."""
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="nasmc",
        description="Adaptive sliding-mode trajectory control of robot manipulators on Pinocchio.",
    )
    parser.add_argument("--version", action="version", version=f"nasmc {__version__}")
    parser.add_argument(
        "--strict",
        action="store_true",
        help="treat nasmc's warnings (start outside the joint limits, odd inertias, missing meshes) as errors",
    )
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (help_text, add_arguments, _) in COMMANDS.items():
        add_arguments(commands.add_parser(name, help=help_text, description=help_text))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Returns:
        The exit status: 0 success, 1 a check that failed, 2 bad input.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help(sys.stderr)
        return 2
    _, _, run = COMMANDS[args.command]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            if args.strict:
                warnings.simplefilter("error", NasmcWarning)
            warnings.showwarning = _show_warning
            return run(args)
    except (NasmcError, NasmcWarning) as error:
        print(f"nasmc {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"nasmc {args.command}: interrupted", file=sys.stderr)
        return 130


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # type: ignore[no-untyped-def]
    """Warnings as one line on stderr, without the source line."""
    print(f"nasmc: warning: {message}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
