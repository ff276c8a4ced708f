"""Running controllers on a :class:`~nasmc.scenarios.Scenario` and comparing them in one table.

Every controller meets the same plant (with its mass error and payload), the same reference and
the same disturbance. Per controller and joint the table gives:

- max |Δq| and rms Δq [deg] (the paper's Eq. 23 and 24; [mm] for prismatic joints);
- rms τ [N·m] (Eq. 25) and the peak |τ| as a fraction of the URDF's effort limit;
- a chattering measure, the total variation of τ per second, Σ_k |τ_{k+1} − τ_k| / duration
  [N·m/s]: a smooth law that tracks a slow reference scores of the order of its torque range
  per period of the reference, a switching law adds about 2 K2 per sign change of η;
- how often the torque saturated at the effort limit [% of the steps];

and per controller that estimates parameters the final parameter error ‖θ̂ − θ_true‖ in
base-parameter coordinates, beside its initial value. Standard parameters are not identifiable
(many combinations give the same torques), so only the base parameters θ_base = E θ
(:func:`nasmc.base_parameters`) have a true value that θ̂ can converge to; standard estimates
are mapped to E θ̂ first. The true value is that of the plant at the end of the run. The norm
mixes units (kg, kg·m, kg·m²); compare the final value with the initial one.

A controller whose run diverges is a row that says when and why. The text table, one run's
metrics and the comparison figure are formatted by :mod:`nasmc.studies.comparison_table`
(re-exported here).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..common.output import check_folder_target, output_folder
from ..common.progress import Progress
from ..errors import CallbackError, ParameterError, SimulationError, UnknownNameError
from ..results.result import Result
from ..simulation.simulator import simulate
from .comparison_table import METRIC_COLUMNS, format_metrics, format_table, plot_comparison
from .scenarios import Scenario

__all__ = [
    "FIELDS",
    "JOINT_FIELDS",
    "METRIC_COLUMNS",
    "RUN_FILES",
    "Comparison",
    "ComparisonRow",
    "check_run_outputs",
    "compare",
    "format_metrics",
    "format_table",
    "measure",
    "parameter_error",
    "plot_comparison",
    "run_and_save",
    "run_controller",
    "run_files",
    "scenario_summary",
    "torque_variation",
]

#: The per-joint fields of a comparison row, in table order.
JOINT_FIELDS = (
    "err_max_deg",
    "err_rms_deg",
    "tau_rms_nm",
    "tau_peak_fraction",
    "tau_variation_nm_per_s",
    "saturation_fraction",
)
#: Every field of :meth:`ComparisonRow.to_dict`.
FIELDS = (
    "controller",
    "status",
    "diverged",
    "cause",
    "message",
    "diverged_at_s",
    "joint_names",
    "error_units",
    *JOINT_FIELDS,
    "parameter_error",
    "parameter_error_initial",
    "parameter_coordinates",
    "us_per_call",
)


@dataclass(frozen=True, eq=False)
class ComparisonRow:
    """The measurements of one controller on a scenario; per-joint arrays have shape (ndof,).

    Attributes:
        controller: The controller's name.
        joint_names: The joints.
        error_units: ``"deg"`` or ``"mm"`` per joint.
        err_max_deg: max |Δq| (Eq. 23) [deg], or None if the run diverged.
        err_rms_deg: rms Δq (Eq. 24) [deg], or None.
        tau_rms_nm: rms τ (Eq. 25) [N·m], or None.
        tau_peak_fraction: max |τ| / effort limit, NaN where the URDF gives no limit, or None.
        tau_variation_nm_per_s: Σ |τ_{k+1} − τ_k| / duration [N·m/s], or None.
        saturation_fraction: Fraction of the steps with the torque at its limit, or None.
        parameter_error: Final ‖θ̂ − θ_true‖ in base-parameter coordinates, or None when the
            controller estimates nothing (or diverged).
        parameter_error_initial: ‖θ̂(0) − θ_true‖ in the same coordinates, or None.
        us_per_call: Mean time of one controller call [µs], or None.
        diverged_at_s: When the run diverged [s], or None.
        message: Why it diverged, or ``""``.
        cause: The diagnosed cause of a divergence (``nasmc.simulation.diagnosis.CAUSES``), or ``""``.
        result: The run, or None if it diverged.
    """

    controller: str
    joint_names: tuple[str, ...]
    error_units: tuple[str, ...]
    err_max_deg: NDArray[np.float64] | None = None
    err_rms_deg: NDArray[np.float64] | None = None
    tau_rms_nm: NDArray[np.float64] | None = None
    tau_peak_fraction: NDArray[np.float64] | None = None
    tau_variation_nm_per_s: NDArray[np.float64] | None = None
    saturation_fraction: NDArray[np.float64] | None = None
    parameter_error: float | None = None
    parameter_error_initial: float | None = None
    us_per_call: float | None = None
    diverged_at_s: float | None = None
    message: str = ""
    cause: str = ""
    result: Result | None = field(default=None, repr=False, compare=False)

    @property
    def diverged(self) -> bool:
        """Whether the run diverged."""
        return self.diverged_at_s is not None

    def to_dict(self) -> dict[str, Any]:
        """Every field in :data:`FIELDS` as JSON-ready values (null where not measured)."""
        values: dict[str, Any] = {
            "controller": self.controller,
            "status": "diverged" if self.diverged else "ok",
            "diverged": self.diverged,
            "cause": self.cause,
            "message": self.message,
            "diverged_at_s": self.diverged_at_s,
            "joint_names": list(self.joint_names),
            "error_units": list(self.error_units),
        }
        for key in JOINT_FIELDS:
            array = getattr(self, key)
            values[key] = None if array is None else [_json_number(v) for v in array]
        values["parameter_error"] = _json_number(self.parameter_error)
        values["parameter_error_initial"] = _json_number(self.parameter_error_initial)
        values["parameter_coordinates"] = "base" if self.parameter_error is not None else None
        values["us_per_call"] = _json_number(self.us_per_call)
        return values


@dataclass(frozen=True, eq=False)
class Comparison:
    """Every controller's row on one scenario.

    Attributes:
        scenario: The scenario they ran on.
        rows: One row per controller, in run order.
    """

    scenario: Scenario
    rows: tuple[ComparisonRow, ...]

    def to_list(self) -> list[dict[str, Any]]:
        """The rows as a list of JSON-ready objects (see :meth:`ComparisonRow.to_dict`)."""
        return [row.to_dict() for row in self.rows]

    def to_dict(self) -> dict[str, Any]:
        """``{"robot", "scenario": scenario_summary(...), "rows": to_list()}``, JSON-ready."""
        return {"robot": self.scenario.model.name, "scenario": scenario_summary(self.scenario), "rows": self.to_list()}

    def to_json(self) -> str:
        """:meth:`to_dict` as a JSON string."""
        return json.dumps(self.to_dict())

    def format_table(self) -> str:
        """The comparison as a text table, one line per controller and joint."""
        return format_table(self)

    @property
    def diverged(self) -> list[str]:
        """The controllers whose run diverged."""
        return [row.controller for row in self.rows if row.diverged]


def run_controller(scenario: Scenario, name: str, progress: Callable[[float], None] | None = None) -> Result:
    """Simulate one controller of a scenario.

    Args:
        scenario: The scenario.
        name: The controller's name (see :data:`nasmc.controllers.CONTROLLERS`).
        progress: Progress callback, as for :func:`nasmc.simulate`.

    Returns:
        The result; its metadata names the scenario.

    Raises:
        UnknownNameError: The scenario has no gains for that controller.
        SimulationError: The run diverged.
    """
    controller = scenario.controller(name)
    return simulate(
        scenario.plant,
        controller,
        scenario.reference,
        scenario.duration,
        scenario.control_rate,
        scenario.disturbance,
        torque_limit=scenario.torque_limit,
        plant_changes=scenario.plant_changes,
        progress=progress,
        meta={
            "scenario": scenario.name,
            "mass_factor": scenario.mass_factor,
            "payload": None if scenario.payload is None else vars(scenario.payload),
        },
    )


def scenario_summary(scenario: Scenario) -> dict[str, Any]:
    """What a scenario is, JSON-ready: its name, robot, duration [s], rate [Hz], mass error, payload."""
    return {
        "name": scenario.name,
        "robot": scenario.model.name,
        "duration_s": scenario.duration,
        "control_rate_hz": scenario.control_rate,
        "mass_factor": scenario.mass_factor,
        "payload": None if scenario.payload is None else {k: _plain(v) for k, v in vars(scenario.payload).items()},
        "torque_limit": scenario.torque_limit,
        "bandwidth_hz": scenario.bandwidth_hz,
    }


def _plain(value: Any) -> Any:
    """A JSON-ready copy of a number, array or string."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def compare(
    scenario: Scenario,
    controllers: Sequence[str] | None = None,
    progress: Progress | None = None,
) -> Comparison:
    """Run every controller on the scenario and measure each run.

    Args:
        scenario: The scenario.
        controllers: Names of the controllers to run; default all the scenario has gains for.
        progress: Shows one phase per controller (``simulate NAME``); default silent.

    Returns:
        The comparison; a diverged run is a row with ``diverged_at_s`` and ``message`` set.

    Raises:
        UnknownNameError: A controller name the scenario has no gains for.
    """
    names = scenario.controller_names if controllers is None else list(controllers)
    for name in names:
        if name not in scenario.gains:
            raise UnknownNameError("controller", name, scenario.controller_names)
    progress = progress if progress is not None else Progress.quiet()
    rows = []
    for name in names:
        try:
            with progress.phase(f"simulate {name}", total=scenario.duration, unit="s simulated") as phase:
                result = run_controller(scenario, name, phase.fraction)
        except (SimulationError, CallbackError) as error:
            rows.append(
                ComparisonRow(
                    controller=name,
                    joint_names=tuple(scenario.model.joint_names),
                    error_units=_units(scenario.model.joint_kinds),
                    diverged_at_s=float(error.time if error.time is not None else 0.0),
                    message=str(error),
                    cause=_cause(error),
                )
            )
            continue
        rows.append(measure(result, scenario, name))
    return Comparison(scenario, tuple(rows))


def measure(result: Result, scenario: Scenario, name: str | None = None) -> ComparisonRow:
    """The comparison row of one run of a scenario.

    Args:
        result: The run.
        scenario: The scenario it ran (its plant and effort limits).
        name: The controller's name; default the one in the result's metadata.

    Returns:
        The row.
    """
    metrics = result.metrics(oscillation=False)  # the row shows Table 2's indices, not Table 4's
    effort = scenario.model.limits.effort
    peak = np.abs(result.tau).max(axis=0) / effort
    peak = np.where(np.isfinite(effort), peak, np.nan)
    saturation = result.meta.get("saturation")
    saturated = (
        np.asarray(saturation["active_fraction"], dtype=float) if saturation else np.zeros(result.ndof, dtype=float)
    )
    errors = parameter_error(result, scenario)
    timing = result.meta.get("timing", {})
    return ComparisonRow(
        controller=name or str(result.meta.get("controller")),
        joint_names=tuple(result.joint_names),
        error_units=metrics.error_units,
        err_max_deg=metrics.err_max_deg,
        err_rms_deg=metrics.err_rms_deg,
        tau_rms_nm=metrics.tau_rms_nm,
        tau_peak_fraction=peak,
        tau_variation_nm_per_s=torque_variation(result),
        saturation_fraction=saturated,
        parameter_error=None if errors is None else errors[0],
        parameter_error_initial=None if errors is None else errors[1],
        us_per_call=timing.get("us_per_call"),
        result=result,
    )


def torque_variation(result: Result) -> NDArray[np.float64]:
    """The chattering measure Σ_k |τ_{k+1} − τ_k| / duration per joint [N·m/s].

    The duration is that of the run, N / control_rate.
    """
    duration = result.steps / result.control_rate
    return np.abs(np.diff(result.tau, axis=0)).sum(axis=0) / duration


def parameter_error(result: Result, scenario: Scenario) -> tuple[float, float] | None:
    """Final and initial ‖θ̂ − θ_true‖ in base-parameter coordinates, or None without an estimate.

    θ_true is the base-parameter vector of the plant at the end of the run (payload included if
    it is still attached). Standard estimates are mapped to base coordinates by E.
    """
    if result.theta_hat is None:
        return None
    base = scenario.model.base_parameters()
    true = base.from_standard(scenario.final_plant.parameters)
    first, last = result.theta_hat[0], result.theta_hat[-1]
    if first.shape[0] == scenario.model.parameter_count:
        first, last = base.from_standard(first), base.from_standard(last)
    if first.shape != true.shape:
        return None
    return float(np.linalg.norm(last - true)), float(np.linalg.norm(first - true))


#: The fewest control steps a saved run may have (its metrics need three samples).
MIN_STEPS = 3

#: Files :func:`run_and_save` writes, by key.
RUN_FILES = {
    "result": "result.npz",
    "tracking": "tracking.png",
    "error": "error.png",
    "torque": "torque.png",
    "estimate": "estimate.png",
}


def run_files(out: str | Path, estimates: bool) -> dict[str, Path]:
    """The files :func:`run_and_save` writes into ``out`` (the estimate figure only with an estimate)."""
    folder = Path(out)
    return {key: folder / name for key, name in RUN_FILES.items() if key != "estimate" or estimates}


def check_run_outputs(scenario: Scenario, name: str, out: str | Path, force: bool = False) -> dict[str, Path]:
    """The files :func:`run_and_save` would write for this controller, refused if they cannot be.

    Checked before anything runs: the folder's path, its disk (writable, not full), and an
    earlier run in it (see :func:`nasmc.common.output.check_folder_target`); and that the
    run has the three control steps the metrics need.

    Raises:
        UnknownNameError: The scenario has no gains for ``name``.
        OutputExistsError: ``out`` holds an earlier run and ``force`` is false.
        OutputError: ``out`` cannot be written.
        ParameterError: The run is shorter than three control steps.
    """
    targets = run_files(out, scenario.controller(name).estimate is not None)
    check_folder_target(out, force, RUN_FILES.values())
    check_run_length(scenario.duration, scenario.control_rate)
    return targets


def check_run_length(duration: float, control_rate: float) -> None:
    """Refuse a run shorter than the three control steps its metrics and figures need.

    Raises:
        ParameterError: Naming the duration [s] and the shortest one accepted.
    """
    if round(duration * control_rate) < MIN_STEPS:
        raise ParameterError(
            "duration",
            duration,
            f"the run would have {round(duration * control_rate)} control steps at {control_rate:g} Hz, the metrics "
            f"need at least {MIN_STEPS}; use a duration of at least {MIN_STEPS / control_rate:g} s",
        )


def run_and_save(
    scenario: Scenario,
    name: str,
    out: str | Path | None,
    force: bool = False,
    progress: Progress | None = None,
) -> tuple[Result, list[Path]]:
    """Run one controller and write its result and figures, never over an earlier run unless ``force``.

    The folder is built beside ``out`` and moved into place when every file is written
    (:func:`nasmc.common.output.output_folder`): it is complete or absent, also after Ctrl-C,
    SIGTERM or a full disk, and with ``force`` it holds this run's files only. While it is
    built, another run on the same ``out`` stops at once with :class:`OutputBusyError`.

    Args:
        scenario: The scenario.
        name: The controller's name.
        out: Folder for ``result.npz`` and the figures, or None to write nothing.
        force: Replace the folder of an earlier run.
        progress: Shows the phases (simulate, result file, figures); default silent.

    Returns:
        The result and the paths written.

    Raises:
        OutputExistsError: ``out`` holds an earlier run and ``force`` is false (checked before
            the run).
        OutputError, OutputBusyError: ``out`` cannot be written, or another run writes it.
        SimulationError: The run diverged.
    """
    progress = progress if progress is not None else Progress.quiet()
    if out is None:
        return _simulate_shown(scenario, name, progress), []
    targets = check_run_outputs(scenario, name, out, force)
    with output_folder(out, force, RUN_FILES.values()) as folder:
        result = _simulate_shown(scenario, name, progress)
        from ..results import plotting

        with progress.phase("result file", total=1, unit="file"):
            result.save(folder.file(RUN_FILES["result"]))
        figures = [key for key in targets if key != "result"]
        with progress.phase("figures", total=len(figures), unit="figures") as phase:
            for key in figures:
                plotting.save_figure(plotting.plot(result, key), folder.file(RUN_FILES[key]))
                phase.advance()
    return result, list(targets.values())


def _simulate_shown(scenario: Scenario, name: str, progress: Progress) -> Result:
    """:func:`run_controller` as the ``simulate`` phase of ``progress``."""
    with progress.phase("simulate", total=scenario.duration, unit="s simulated") as phase:
        return run_controller(scenario, name, phase.fraction)


def _units(kinds: Sequence[str]) -> tuple[str, ...]:
    return tuple("mm" if kind == "prismatic" else "deg" for kind in kinds)


def _json_number(value: float | None) -> float | None:
    if value is None:
        return None
    number = float(value)
    return number if np.isfinite(number) else None


def _cause(error: SimulationError | CallbackError) -> str:
    """The diagnosed cause of a diverged row (``nasmc.simulation.diagnosis.CAUSES``)."""
    if isinstance(error, SimulationError):
        return error.cause or "unknown"
    return "non_finite_reference" if error.source.startswith("reference") else "non_finite_controller_output"
