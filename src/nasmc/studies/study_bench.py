"""Study throughput for ``nasmc bench``: runs per second on 1 and 2 Dask workers, and a run's cost in a study.

All numbers come from one LocalCluster of 2 worker processes (each warmed up first, so that
starting the workers, importing nasmc and building the robot are not counted), in ``repeat``
rounds whose medians are reported; each round runs, one after the other, a bare
:func:`nasmc.simulate` of each of the study's runs in the first worker, the study on that worker
alone, and the study on both. Interleaving the three keeps them under the same conditions when the
machine is shared. The overhead of a run inside a study is its share of the 1-worker study's wall
time over the mean bare simulate: scheduling, building the run's plant, measuring the row and
sending it back.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from typing import Any

from .cluster import connect
from .single_run import simulate_scenario
from .study import study
from .study_definition import parse_study
from .study_worker import base_scenario, run_one, run_scenario

#: The benchmark study: the two-link preset over sampled plants, 2 s at its 10 kHz.
BENCH_STUDY: dict[str, Any] = {
    "name": "bench",
    "robot": "two_link",
    "duration": 2.0,
    "controllers": ["adaptive_sliding_mode"],
    "sampling": "lhs",
    "seed": 0,
    "factors": {"mass_scale": {"low": 0.7, "high": 1.3}, "vibration_seed": "spawn"},
}


def _bare_seconds(definition: dict[str, Any]) -> float:
    """Mean wall time of a bare simulate over every run of the study, one after the other [s].

    Each run's plant, controller and disturbance are built before its clock starts; no row is
    measured and Dask is not involved: what a user's own loop of ``simulate`` calls would cost.
    """
    from ..control import CONTROLLERS

    chosen = parse_study(definition)
    base = base_scenario(chosen)
    runs = chosen.runs()
    run_one(chosen, runs[0])  # warm-up
    total = 0.0
    for run in runs:
        scenario, gains, sensor = run_scenario(base, chosen, run)
        controller = CONTROLLERS[run.controller](scenario.model, **gains)
        start = time.perf_counter()
        simulate_scenario(scenario, controller, sensor=sensor)
        total += time.perf_counter() - start
    return total / len(runs)


def study_throughput(
    runs: int = 16, duration: float = 2.0, repeat: int = 3, progress: Callable[[str], None] | None = None
) -> dict[str, Any]:
    """Runs per second of one study on 1 and on 2 LocalCluster workers, and a run's overhead in a study.

    Args:
        runs: Runs of the timed study.
        duration: Simulated time of each run [s].
        repeat: Rounds of the three measurements (medians are reported).
        progress: Called with a short label before each measurement.

    Returns:
        ``{"runs", "duration_s", "bare_run_s", "runs_per_second": {"1": ..., "2": ...},
        "scaling_2_over_1", "run_in_study_s", "study_overhead", "row_s", "row_overhead"}``
        (overhead: the 1-worker study's seconds per run over the bare simulate's, minus 1; row: the
        mean ``wall_s`` of a row, the run with its plant, simulate and measures in the worker).
    """
    say = progress or (lambda _: None)
    definition = {**BENCH_STUDY, "duration": duration, "samples": runs}
    timed = {**definition, "batch_size": max(1, runs // 8)}
    seconds: dict[str, list[float]] = {"1": [], "2": []}
    bares, rows = [], []
    with connect(workers=2) as runner:
        first, second = sorted(runner.client.scheduler_info()["workers"])
        alone = runner.only(first)
        warm = {**definition, "samples": 2, "seed": 1, "batch_size": 1}
        for worker in (first, second):  # each imports nasmc and builds the robot
            study(warm, runner=runner.only(worker), progress=None)
        for attempt in range(repeat):
            say(f"study of {runs} runs on 1 and on 2 workers, {attempt + 1} of {repeat}")
            bares.append(runner.client.submit(_bare_seconds, definition, pure=False, workers=[first]).result())
            for key, chosen in (("1", alone), ("2", runner)):
                start = time.perf_counter()
                table = study(timed, runner=chosen, progress=None).table
                seconds[key].append(time.perf_counter() - start)
                if key == "1":
                    rows.append(float(table["wall_s"].mean()))
    rates = {key: runs / statistics.median(values) for key, values in seconds.items()}
    bare, row = statistics.median(bares), statistics.median(rows)
    per_run = 1.0 / rates["1"]
    return {
        "study": "two_link preset, adaptive sliding mode, Latin hypercube over mass ±30 % and vibration seeds",
        "runs": runs,
        "duration_s": duration,
        "bare_run_s": bare,
        "runs_per_second": rates,
        "scaling_2_over_1": rates["2"] / rates["1"],
        "run_in_study_s": per_run,
        "study_overhead": per_run / bare - 1.0,
        "row_s": row,
        "row_overhead": row / bare - 1.0,
    }


def format_throughput(report: dict[str, Any]) -> list[str]:
    """The throughput report as lines of ``nasmc bench``'s table."""
    rates = report["runs_per_second"]
    return [
        f"{'study, 1 worker [runs/s]':38s}{rates['1']:10.2f}   ({report['runs']} runs of {report['duration_s']:g} s)",
        f"{'study, 2 workers [runs/s]':38s}{rates['2']:10.2f}   (scaling {report['scaling_2_over_1']:.2f}×)",
        f"{'run in a study / bare simulate':38s}{1 + report['study_overhead']:10.3f}   "
        f"({report['run_in_study_s'] * 1e3:.1f} ms vs {report['bare_run_s'] * 1e3:.1f} ms; "
        f"in the worker {report.get('row_s', float('nan')) * 1e3:.1f} ms)",
    ]
