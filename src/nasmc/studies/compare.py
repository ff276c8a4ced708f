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

A controller whose run diverges is a row that says when and why.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..common.output import check_folder_target, output_folder
from ..errors import ParameterError, SimulationError, UnknownNameError
from ..results.result import Result
from ..simulation.simulator import simulate
from .scenarios import Scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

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

    def to_json(self) -> str:
        """:meth:`to_list` as a JSON string."""
        return json.dumps(self.to_list())

    def format_table(self) -> str:
        """The comparison as a text table, one line per controller and joint."""
        return format_table(self)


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


def compare(
    scenario: Scenario,
    controllers: Sequence[str] | None = None,
    progress: Callable[[str, float], None] | None = None,
) -> Comparison:
    """Run every controller on the scenario and measure each run.

    Args:
        scenario: The scenario.
        controllers: Names of the controllers to run; default all the scenario has gains for.
        progress: Called with the controller's name and the completed fraction of its run.

    Returns:
        The comparison; a diverged run is a row with ``diverged_at_s`` and ``message`` set.

    Raises:
        UnknownNameError: A controller name the scenario has no gains for.
    """
    names = scenario.controller_names if controllers is None else list(controllers)
    for name in names:
        if name not in scenario.gains:
            raise UnknownNameError("controller", name, scenario.controller_names)
    rows = []
    for name in names:
        callback = None if progress is None else _bind(progress, name)
        try:
            result = run_controller(scenario, name, callback)
        except SimulationError as error:
            rows.append(
                ComparisonRow(
                    controller=name,
                    joint_names=tuple(scenario.model.joint_names),
                    error_units=_units(scenario.model.joint_kinds),
                    diverged_at_s=float(error.time),
                    message=str(error),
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
    metrics = result.metrics()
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


def format_table(comparison: Comparison) -> str:
    """The comparison as text: one line per controller and joint, then the parameter errors."""
    header = (
        f"{'controller':22s} {'joint':22s} {'max|Δq|':>9s} {'rms Δq':>9s} {'rms τ':>9s} "
        f"{'peak τ':>8s} {'TV(τ)':>10s} {'sat.':>6s}"
    )
    units = f"{'':22s} {'':22s} {'[deg]':>9s} {'[deg]':>9s} {'[N·m]':>9s} {'/limit':>8s} {'[N·m/s]':>10s} {'[%]':>6s}"
    lines = [header, units, "-" * len(header)]
    for row in comparison.rows:
        if row.diverged:
            lines.append(f"{row.controller:22s} DIVERGED at t = {row.diverged_at_s:.4g} s")
            lines.append(f"{'':22s} {row.message}")
            continue
        for i, joint in enumerate(row.joint_names):
            label = joint if row.error_units[i] == "deg" else f"{joint} [mm]"
            lines.append(
                f"{row.controller if i == 0 else '':22s} {label[:22]:22s} "
                f"{row.err_max_deg[i]:9.4f} {row.err_rms_deg[i]:9.4f} {row.tau_rms_nm[i]:9.3f} "  # type: ignore[index]
                f"{_fraction(row.tau_peak_fraction[i]):>8s} {row.tau_variation_nm_per_s[i]:10.1f} "  # type: ignore[index]
                f"{100 * row.saturation_fraction[i]:6.1f}"  # type: ignore[index]
            )
    estimated = [row for row in comparison.rows if row.parameter_error is not None]
    if estimated:
        lines += ["", "Parameter error ‖θ̂ − θ_true‖ in base-parameter coordinates (θ_true: the plant at the end)"]
        for row in estimated:
            lines.append(
                f"  {row.controller:22s} final {row.parameter_error:.4g}, initial {row.parameter_error_initial:.4g}"
            )
    timed = [row for row in comparison.rows if row.us_per_call is not None]
    if timed:
        lines += [
            "",
            "Controller time per call [µs]: " + ", ".join(f"{r.controller} {r.us_per_call:.1f}" for r in timed),
        ]
    return "\n".join(lines)


def format_metrics(result: Result) -> str:
    """The paper's metrics of one run (the keys of :meth:`nasmc.Metrics.to_dict`), one line per joint."""
    metrics = result.metrics().to_dict()
    labels = {
        "err_max_deg": "max|Δq| [deg]",
        "err_rms_deg": "rms Δq [deg]",
        "tau_rms_nm": "rms τ [N·m]",
        "tau_osc_hz": "τ osc. [Hz]",
        "tau_settling_s": "settling [s]",
    }
    lines = [f"{'joint':22s}" + "".join(f"{labels.get(key, key):>15s}" for key in metrics)]
    for i, joint in enumerate(result.joint_names):
        lines.append(f"{joint[:22]:22s}" + "".join(f"{values[i]:15.4f}" for values in metrics.values()))
    saturation = result.meta.get("saturation")
    if saturation:
        shown = ", ".join(f"{100 * v:.1f}" for v in saturation["active_fraction"])
        lines.append(f"torque at the effort limit [% of steps]: {shown}")
    return "\n".join(lines)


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
    progress: Callable[[float], None] | None = None,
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
        progress: Progress callback.

    Returns:
        The result and the paths written.

    Raises:
        OutputExistsError: ``out`` holds an earlier run and ``force`` is false (checked before
            the run).
        OutputError, OutputBusyError: ``out`` cannot be written, or another run writes it.
        SimulationError: The run diverged.
    """
    if out is None:
        return run_controller(scenario, name, progress), []
    targets = check_run_outputs(scenario, name, out, force)
    with output_folder(out, force, RUN_FILES.values()) as folder:
        result = run_controller(scenario, name, progress)
        from ..results import plotting

        result.save(folder.file(RUN_FILES["result"]))
        for key in targets:
            if key != "result":
                plotting.save_figure(plotting.plot(result, key), folder.file(RUN_FILES[key]))
    return result, list(targets.values())


def plot_comparison(comparison: Comparison) -> Figure:
    """A figure of the error norm ‖Δq‖ [deg] and the torque norm ‖τ‖ [N·m] of every run over time."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(9.0, 6.0), layout="constrained")
    error_axis, torque_axis = figure.subplots(2, 1, sharex=True)
    figure.suptitle(f"Controllers compared: {comparison.scenario.name}")
    for row in comparison.rows:
        if row.result is None:
            continue
        result = row.result
        error_axis.plot(result.t, np.rad2deg(np.linalg.norm(result.error, axis=1)), lw=0.8, label=row.controller)
        torque_axis.plot(result.t, np.linalg.norm(result.tau, axis=1), lw=0.5, label=row.controller)
    error_axis.set_yscale("log")
    error_axis.set_ylabel("‖Δq‖ [deg]")
    torque_axis.set_ylabel("‖τ‖ [N·m]")
    torque_axis.set_xlabel("time [s]")
    for axis in (error_axis, torque_axis):
        axis.grid(alpha=0.3)
    error_axis.legend(fontsize="small", ncol=2)
    payload = comparison.scenario.payload
    if payload is not None:
        for axis in (error_axis, torque_axis):
            axis.axvspan(payload.start, min(payload.end, comparison.scenario.duration), color="0.9", zorder=0)
    return figure


def _bind(progress: Callable[[str, float], None], name: str) -> Callable[[float], None]:
    return lambda fraction: progress(name, fraction)


def _units(kinds: Sequence[str]) -> tuple[str, ...]:
    return tuple("mm" if kind == "prismatic" else "deg" for kind in kinds)


def _fraction(value: float) -> str:
    return "—" if not np.isfinite(value) else f"{value:.3f}"


def _json_number(value: float | None) -> float | None:
    if value is None:
        return None
    number = float(value)
    return number if np.isfinite(number) else None
