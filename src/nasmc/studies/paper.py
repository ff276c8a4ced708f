"""Everything specific to the paper's two-link study (Mustafa, Hamarash and Crane, 2020, Section 4).

Errata and choices (see docs/reproduction.md):

- Eq. 21 prints e^(−0.03); the reference decays as e^(−0.03 t) (only then does Eq. 22 hold).
- The printed M11 has cos q1 (it is cos q2) and M21 = m2 l2² + 2 m2 l1 l2 cos q2 (it is M12);
  ``robots/two_link.urdf`` is the point-mass arm of the printed equations.
- Λ = diag[1 1 1] is 3×3 but the parameter vector is never listed; Λ = 1 for every adapted
  parameter here.
- The arm starts at rest at q_d(0) (Eq. 22); θ̂(0) = 0; 20 s; control at 10 kHz.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..common.output import output_folder
from ..common.progress import Progress
from ..control import AdaptiveSlidingMode
from ..model.catalog import load_example
from ..model.robot import Robot
from ..results.result import Result
from ..signals.disturbances import Disturbance, GaussianVibration, PiecewiseConstant
from ..signals.references import Sinusoid
from ..simulation.simulator import simulate

#: The paper's gains (Section 4): K1, K2, σ per joint and Λ.
GAINS: dict[str, Any] = {"K1": [80.0, 60.0], "K2": [2.0, 1.5], "sigma": [5.0, 5.0], "Lambda": 1.0}
#: The paper's simulated time [s] (its figures span 20 s).
DURATION = 20.0
#: Our controller rate [Hz]: these gains are unstable at 1 kHz on this light arm.
CONTROL_RATE = 10_000.0
#: Vibration: variance per joint [(N·m)²] and sample time [s].
VIBRATION_VARIANCE = (0.01, 0.015)
VIBRATION_SAMPLE_TIME = 0.01

#: Table 2 of the paper, per joint: max |Δq| [deg], rms Δq [deg], rms τ [N·m].
TABLE_2 = {"err_max_deg": [0.9756, 0.4804], "err_rms_deg": [0.1199, 0.0385], "tau_rms_nm": [1.8105, 1.6727]}
#: Table 3 of the paper: controller calls, time per call [ms], total time [s].
TABLE_3 = {"calls": 344013, "ms_per_call": 0.0062, "total_s": 2.14}
#: Table 4 of the paper, per joint: maximum torque oscillation [kHz], settling time [s].
TABLE_4 = {"tau_osc_khz": [1.01, 0.98], "tau_settling_s": [15.2, 13.5]}
#: The paper's values under the keys of :meth:`nasmc.Metrics.to_dict`.
PAPER_METRICS: dict[str, list[float]] = {
    **TABLE_2,
    "tau_osc_hz": [1000.0 * f for f in TABLE_4["tau_osc_khz"]],
    "tau_settling_s": TABLE_4["tau_settling_s"],
}


def robot() -> Robot:
    """The paper's arm: ``robots/two_link.urdf`` with g = 9.807 m/s²."""
    return load_example("two_link")


def reference() -> Sinusoid:
    """Eq. 21: q_d1 = 114.95° sin(1.5 t) e^(−0.03 t), q_d2 = 85.94° cos(2 t) e^(−0.03 t)."""
    return Sinusoid(
        amplitude=np.deg2rad([114.95, 85.94]),
        angular_frequency=[1.5, 2.0],
        phase=[0.0, np.pi / 2],
        decay=[0.03, 0.03],
    )


def payload() -> PiecewiseConstant:
    """τ_l: 0.65 / 0.75 N·m on 4–8 s, 0.15 / 0.25 N·m on 8–10 s, zero otherwise."""
    return PiecewiseConstant([(4.0, 8.0, [0.65, 0.75]), (8.0, 10.0, [0.15, 0.25])])


def vibration(seed: int = 0) -> GaussianVibration:
    """τ_v: zero-mean Gaussian, variance [0.01, 0.015] (N·m)², held over 0.01 s, seeded."""
    return GaussianVibration(VIBRATION_VARIANCE, VIBRATION_SAMPLE_TIME, seed=seed)


def disturbance(seed: int = 0, vibration_on: bool = True) -> Disturbance:
    """τ_v + τ_l, or τ_l alone."""
    return payload() + vibration(seed) if vibration_on else payload()


def controller(model: Robot | None = None, **overrides: Any) -> AdaptiveSlidingMode:
    """The paper's controller: K1 = diag(80, 60), K2 = diag(2, 1.5), σ = diag(5, 5), Λ = 1, θ̂(0) = 0.

    Args:
        model: The controller's model (default the paper's arm).
        overrides: Other keyword arguments of :class:`nasmc.AdaptiveSlidingMode`.
    """
    return AdaptiveSlidingMode(model if model is not None else robot(), **{**GAINS, **overrides})


def run(
    seed: int = 0,
    vibration: bool = True,
    duration: float = DURATION,
    control_rate: float = CONTROL_RATE,
    progress: Callable[[float], None] | None = None,
    **controller_options: Any,
) -> Result:
    """The paper's study: its arm, reference, disturbances and gains.

    Args:
        seed: Seed of the vibration.
        vibration: Include the vibration torque τ_v (the payload τ_l is always on).
        duration: Simulated time [s].
        control_rate: Controller rate [Hz].
        progress: Progress callback, as for :func:`nasmc.simulate`.
        controller_options: Overrides of the controller's options (e.g. ``switching="tanh"``).

    Returns:
        The result.
    """
    arm = robot()
    return simulate(
        arm,
        controller(arm, **controller_options),
        reference(),
        duration,
        control_rate,
        disturbance(seed, vibration),
        dq0=np.zeros(2),
        progress=progress,
        meta={"scenario": "paper", "seed": seed, "vibration": vibration},
    )


def ideal_torque_rms(duration: float = DURATION, rate: float = 1000.0) -> dict[str, list[float]]:
    """RMS along the paper's reference of the torques any accurate tracker must produce.

    Exact tracking of q_d needs τ = M q̈_d + C q̇_d + g + τ_d; its gravity part alone has an RMS
    that bounds what Table 2's τ_rms can be for a controller that tracks.

    Args:
        duration: Time span [s].
        rate: Sampling rate [Hz].

    Returns:
        Per joint [N·m]: ``"gravity"`` (g along q_d), ``"inverse_dynamics"`` (M q̈_d + C q̇_d + g),
        and ``"with_payload"`` (plus τ_l).
    """
    arm = robot()
    t = np.arange(round(duration * rate)) / rate
    q, dq, ddq = reference().evaluate(t)
    gravity = np.array([arm.gravity(x) for x in q])
    dynamics = np.array([arm.inverse_dynamics(a, b, c) for a, b, c in zip(q, dq, ddq, strict=True)])
    loaded = dynamics + payload().torque(t)

    def rms(values: np.ndarray) -> list[float]:
        return [float(v) for v in np.sqrt(np.mean(values**2, axis=0))]

    return {"gravity": rms(gravity), "inverse_dynamics": rms(dynamics), "with_payload": rms(loaded)}


FILES = {
    "result": "result.npz",
    "disturbances": "fig2_disturbances.png",
    "torques": "fig3_torques.png",
    "tracking": "fig4_tracking.png",
    "errors": "fig5_errors.png",
    "animation": "animation.html",
}


def reproduce(
    out: str | Path | None,
    seed: int = 0,
    vibration_on: bool = True,
    progress: Progress | None = None,
    force: bool = False,
    **run_options: Any,
) -> dict[str, Any]:
    """Run the paper's study, write its figures and result, and compare with Tables 2–4.

    Args:
        out: Folder for the files (None writes nothing).
        seed: Vibration seed.
        vibration_on: Include the vibration.
        progress: Shows each phase (simulate, figures, result file, animation); default silent.
        force: Overwrite files of an earlier run in ``out``.
        run_options: Passed to :func:`run` (e.g. ``duration``).

    Returns:
        ``{"metrics", "timing", "paper", "paper_timing", "files", "result"}`` with the
        :class:`Result` under ``"result"`` and the rest JSON-ready.

    Raises:
        nasmc.errors.OutputExistsError: ``out`` holds an earlier run and ``force`` is false.
        nasmc.errors.OutputError: ``out`` cannot be written (checked before the run); the folder is
            complete or absent, also after Ctrl-C, SIGTERM or a full disk.
        nasmc.errors.ParameterError: A duration shorter than the three steps the metrics need.
    """
    from .compare import check_run_length  # compare's scenarios import this module

    progress = progress if progress is not None else Progress.quiet()
    duration = float(run_options.get("duration", DURATION))
    check_run_length(duration, float(run_options.get("control_rate", CONTROL_RATE)))
    targets: dict[str, Path] = {}
    with contextlib.ExitStack() as stack:
        if out is not None:  # checked and claimed before the run; built beside out, moved into place last
            folder = stack.enter_context(output_folder(out, force, FILES.values()))
            targets = {key: folder.final(name) for key, name in FILES.items()}
        with progress.phase("simulate", total=duration, unit="s simulated") as phase:
            result = run(seed=seed, vibration=vibration_on, progress=phase.fraction, **run_options)
        if targets:
            building = {key: folder.file(name) for key, name in FILES.items()}
            write_files(result, building, seed=seed, vibration_on=vibration_on, progress=progress)
    timing = result.meta["timing"]
    return {
        "metrics": result.metrics().to_dict(),
        "timing": {"calls": int(timing["calls"]), "us_per_call": timing["us_per_call"], "total_s": timing["total_s"]},
        "paper": {key: list(values) for key, values in PAPER_METRICS.items()},
        "paper_timing": {
            "calls": TABLE_3["calls"],
            "us_per_call": TABLE_3["ms_per_call"] * 1000.0,
            "total_s": TABLE_3["total_s"],
        },
        "files": [str(targets[key]) for key in FILES] if targets else [],
        "result": result,
    }


def write_files(
    result: Result,
    targets: dict[str, Path],
    *,
    seed: int = 0,
    vibration_on: bool = True,
    force: bool = False,
    progress: Progress | None = None,
) -> None:
    """Write the paper's Figures 2–5, the result file and the animation of a run (:data:`FILES`).

    Args:
        result: The run of :func:`run`.
        targets: The path of each key of :data:`FILES`.
        seed: The vibration's seed (to draw it apart in Figure 2).
        vibration_on: Whether the run had the vibration.
        force: Overwrite existing files.
        progress: Shows the phases; default silent.
    """
    from ..results import plotting

    progress = progress if progress is not None else Progress.quiet()
    parts = {"payload $\\tau_l$": payload().torque(result.t)}
    if vibration_on:
        parts["vibration $\\tau_v$"] = vibration(seed).torque(result.t)
    figures = {
        "disturbances": lambda: plotting.disturbance(result, parts),
        "torques": lambda: plotting.torque(result),
        "tracking": lambda: plotting.tracking(result),
        "errors": lambda: plotting.error(result),
    }
    with progress.phase("figures", total=len(figures), unit="figures") as phase:
        for key, make in figures.items():
            plotting.save_figure(make(), targets[key])
            phase.advance()
    with progress.phase("result file", total=1, unit="file"):
        result.save(targets["result"], overwrite=force)
    with progress.phase("animation", total=1, unit="animation") as phase:
        result.animate(targets["animation"], force=force, progress=phase.fraction)


def format_tables(report: dict[str, Any]) -> str:
    """Tables 2, 3 and 4 with the paper's values beside ours, as text."""
    ours, paper = report["metrics"], report["paper"]
    lines = ["Table 2 — performance summary (ours | paper)", f"{'':26s}{'joint 1':>22s}{'joint 2':>22s}"]
    rows = [
        ("max |Δq| [deg]", "err_max_deg", "{:.4f}"),
        ("rms Δq [deg]", "err_rms_deg", "{:.4f}"),
        ("rms τ [N·m]", "tau_rms_nm", "{:.4f}"),
    ]
    for label, key, form in rows:
        cells = "".join(
            f"{form.format(o):>11s} |{form.format(p):>9s}" for o, p in zip(ours[key], paper[key], strict=True)
        )
        lines.append(f"{label:26s}{cells}")
    timing, paper_timing = report["timing"], report["paper_timing"]
    lines += [
        "",
        "Table 3 — controller computation time (ours | paper)",
        f"{'calls':26s}{timing['calls']:>11d} |{paper_timing['calls']:>9d}",
        f"{'time per call [µs]':26s}{timing['us_per_call']:>11.2f} |{paper_timing['us_per_call']:>9.2f}",
        f"{'total [s]':26s}{timing['total_s']:>11.3f} |{paper_timing['total_s']:>9.3f}",
        "",
        "Table 4 — torque oscillation (ours | paper)",
        f"{'':26s}{'joint 1':>22s}{'joint 2':>22s}",
    ]
    for label, key, scale in (
        ("max oscillation [kHz]", "tau_osc_hz", 1e-3),
        ("settling time [s]", "tau_settling_s", 1),
    ):
        cells = "".join(f"{o * scale:>11.2f} |{p * scale:>9.2f}" for o, p in zip(ours[key], paper[key], strict=True))
        lines.append(f"{label:26s}{cells}")
    return "\n".join(lines)
