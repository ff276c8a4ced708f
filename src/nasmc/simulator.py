"""A digital controller at a fixed rate driving a continuous plant (zero-order hold, fixed-step RK4 on ABA)."""

from __future__ import annotations

import functools
import time
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin
from numpy.typing import NDArray

from . import kernels
from .controllers.base import Controller
from .disturbances import Disturbance
from .errors import DimensionError, NasmcWarning, ParameterError, SimulationError
from .references import Reference
from .result import Result
from .robot import Robot
from .sensing import Sensor
from .validation import as_array, positive_number

#: Largest memory a run's arrays may take [GB]; beyond it simulate refuses the run.
MAX_RESULT_GB = 8.0


def simulate(
    robot: Robot,
    controller: Controller,
    reference: Reference,
    duration: float,
    control_rate: float,
    disturbance: Disturbance | None = None,
    q0: npt.ArrayLike | None = None,
    dq0: npt.ArrayLike | None = None,
    *,
    substeps: int = 1,
    torque_limit: npt.ArrayLike | None = None,
    plant_changes: Sequence[tuple[float, Robot]] = (),
    sensor: Sensor | None = None,
    strict: bool = False,
    velocity_bound: float | None = None,
    progress: Callable[[float], None] | None = None,
    meta: dict[str, Any] | None = None,
) -> Result:
    """Simulate a controller on a plant.

    The controller runs every T = 1 / control_rate seconds on the measured state and holds its
    torque over the period (zero-order hold). The plant M q̈ + C q̇ + g = τ − τ_d (Eq. 1) is
    integrated with ``substeps`` classical RK4 steps per period on Pinocchio's ABA. The
    disturbance is sampled at the start of each RK4 step. The controller is reset first, so the
    same inputs always give the same result.

    Args:
        robot: The plant. The controller may believe in another model (``controller.robot``,
            e.g. from :meth:`Robot.with_parameters`) with the same joints.
        controller: The control law.
        reference: The desired trajectory.
        duration: Simulated time [s]; the run has round(duration · control_rate) steps.
        control_rate: Controller rate [Hz].
        disturbance: External torque τ_d(t) [N·m], or None.
        q0: Initial positions [rad]; default q_d(0).
        dq0: Initial velocities [rad/s]; default zero (the arm at rest).
        substeps: RK4 steps per control period (≥ 1).
        torque_limit: Saturate the applied torque at ±limit per joint [N·m] (``"urdf"`` for the
            URDF's effort limits), or None. The result records the saturated torque the plant
            got in ``tau`` and how often saturation was active in ``meta["saturation"]``.
        plant_changes: (time [s], robot) pairs: from each time on, the plant's dynamics are those
            of that robot (same joints), e.g. a payload attached mid-run
            (:func:`nasmc.uncertainty.with_payload`). The state carries over.
        sensor: Measurement faults (noise, quantisation, delay) between the plant and the
            controller; None for a perfect measurement. The result records the true state.
        strict: Raise instead of warning when q0 is outside the joint limits.
        velocity_bound: A speed [rad/s] beyond which the run is declared diverged; default
            100 × the URDF velocity limit, or 1000 rad/s where none is given.
        progress: Called with the completed fraction (0 to 1) about a hundred times per run.
        meta: Extra metadata to store in the result (e.g. the scenario's seed).

    Returns:
        The result, one row per control step.

    Raises:
        SimulationError: The state left the bound or stopped being finite (when, which joint and
            the likely cause are in the message).
        DimensionError, ParameterError: Inconsistent or invalid arguments.
    """
    n = robot.ndof
    _check_inputs(robot, controller, reference, disturbance)
    duration = positive_number("duration", duration)
    control_rate = positive_number("control_rate", control_rate)
    if not isinstance(substeps, int | np.integer) or substeps < 1:
        raise ParameterError("substeps", substeps, "use an integer >= 1 (RK4 steps per control period)")
    steps = round(duration * control_rate)
    if steps < 1:
        raise ParameterError("duration", duration, f"shorter than one control period ({1 / control_rate:g} s)")
    estimate_size = 0 if controller.estimate is None else controller.estimate.shape[0]
    gigabytes = steps * (substeps + 8) * (n + estimate_size) * 8 / 1e9
    if gigabytes > MAX_RESULT_GB:
        raise ParameterError(
            "duration × control_rate",
            f"{steps} steps",
            f"the result would take about {gigabytes:.3g} GB (the limit is {MAX_RESULT_GB:g} GB); "
            "shorten the duration or lower the control rate",
        )
    period = 1.0 / control_rate
    times = np.arange(steps) / control_rate
    q_des, dq_des, ddq_des = reference.evaluate(times)
    plant_times = np.arange(steps * substeps) / (control_rate * substeps)
    applied = np.zeros((steps * substeps, n)) if disturbance is None else disturbance.torque(plant_times)
    bound = _velocity_bound(robot, velocity_bound)
    limit = _torque_limit(robot, torque_limit)
    saturated = np.zeros(n, dtype=np.int64)
    changes = _plant_changes(robot, plant_changes, control_rate)

    kernels.warm_up()  # compilation is not part of the controller's time
    controller.reset()
    estimate = controller.estimate
    # One extra row: the plant integrates from row k straight into row k + 1; the last row is the
    # final state.
    q_log = np.empty((steps + 1, n))
    dq_log = np.empty((steps + 1, n))
    q_log[0] = q_des[0] if q0 is None else as_array("q0", q0, (n,))
    dq_log[0] = 0.0 if dq0 is None else as_array("dq0", dq0, (n,))
    _check_start(robot, q_log[0], strict)
    measure = _measurement(sensor, steps, n, q_log, dq_log)
    tau_log = np.empty((steps, n))
    eta_log = np.empty((steps, n)) if controller.sliding_variable is not None else None
    theta_log = np.empty((steps, estimate.shape[0])) if estimate is not None else None
    call_seconds = np.empty(steps)
    scratch = [(np.empty(n), np.empty(n)), (np.empty(n), np.empty(n))]
    plant = robot
    integrate = _rk4(plant, period / substeps)
    report_every = max(1, steps // 100)
    clock = time.perf_counter
    wall_start = clock()
    for k in range(steps):
        q, dq = q_log[k], dq_log[k]
        measured_q, measured_dq = (q, dq) if measure is None else measure(k)
        if theta_log is not None:
            theta_log[k] = controller.estimate
        start = clock()
        tau = controller.step(measured_q, measured_dq, q_des[k], dq_des[k], ddq_des[k], period)
        call_seconds[k] = clock() - start
        if limit is not None:
            saturated += np.abs(tau) > limit
            tau = np.clip(tau, -limit, limit)
        tau_log[k] = tau
        if eta_log is not None:
            eta_log[k] = controller.sliding_variable
        if changes and changes[0][0] == k:
            plant = changes.pop(0)[1]
            integrate = _rk4(plant, period / substeps)
        if substeps == 1:
            q, dq = q_log[k + 1], dq_log[k + 1]
            fastest = integrate(q_log[k], dq_log[k], tau - applied[k], q, dq)
        else:
            for s in range(substeps):
                q_next, dq_next = (q_log[k + 1], dq_log[k + 1]) if s == substeps - 1 else scratch[s % 2]
                fastest = integrate(q, dq, tau - applied[k * substeps + s], q_next, dq_next)
                q, dq = q_next, dq_next
        if not fastest <= bound:  # also catches NaN
            raise _divergence(plant, controller, (k + 1) * period, q, dq, bound, control_rate, q_log[0])
        if progress is not None and k % report_every == 0:
            progress(k / steps)
    wall_seconds = clock() - wall_start
    if progress is not None:
        progress(1.0)
    info: dict[str, Any] = {
        "robot": robot.name,
        "urdf_path": robot.urdf_path,
        "gravity": robot.gravity_magnitude,
        "joint_names": robot.joint_names,
        "joint_kinds": robot.joint_kinds,
        "control_rate": control_rate,
        "duration": steps / control_rate,
        "substeps": substeps,
        "controller": controller.name,
        "controller_settings": controller.settings(),
        "plant_parameters": robot.parameters.tolist(),
        "parameter_names": _estimate_names(controller),
        "timing": {
            "calls": steps,
            "total_s": float(call_seconds.sum()),
            "us_per_call": float(call_seconds.mean() * 1e6),
            "median_us_per_call": float(np.median(call_seconds) * 1e6),
            "wall_s": wall_seconds,
        },
        "nasmc_version": _version(),
        "final_state": {"q": q_log[steps].tolist(), "dq": dq_log[steps].tolist(), "t": steps / control_rate},
    }
    if limit is not None:
        info["saturation"] = {
            "limit": limit.tolist(),
            "active_steps": saturated.tolist(),
            "active_fraction": (saturated / steps).tolist(),
        }
    if sensor is not None:
        info["sensor"] = sensor.settings()
    if plant_changes:
        info["plant_changes"] = [
            {"time": float(time_), "parameters": other.parameters.tolist()} for time_, other in plant_changes
        ]
    info.update(meta or {})
    return Result(
        t=times,
        q=q_log[:steps],
        dq=dq_log[:steps],
        q_des=q_des,
        dq_des=dq_des,
        ddq_des=ddq_des,
        tau=tau_log,
        disturbance=applied[::substeps].copy(),
        eta=eta_log,
        theta_hat=theta_log,
        meta=info,
    )


def _rk4(robot: Robot, h: float) -> Callable[..., float]:
    """One classical RK4 step of q̈ = ABA(q, q̇, u) with u held, for the plant ``robot``.

    The returned function takes (q, dq, u, q_out, dq_out), writes the new state into q_out and
    dq_out, and returns max |dq_out|, or nan when the new state is not finite.
    It uses the compiled kernels of :mod:`nasmc.kernels` when enabled.
    """
    if kernels.enabled():
        return _rk4_compiled(robot, h)
    return _rk4_plain(robot, h)


def _rk4_plain(robot: Robot, h: float) -> Callable[..., float]:
    model, data, config = robot.model, robot.data, robot.configuration_function()
    aba = pin.aba
    half, sixth = 0.5 * h, h / 6.0

    def step(
        q: NDArray[np.float64],
        dq: NDArray[np.float64],
        u: NDArray[np.float64],
        q_out: NDArray[np.float64],
        dq_out: NDArray[np.float64],
    ) -> float:
        a1 = aba(model, data, config(q), dq, u)
        q2, v2 = q + half * dq, dq + half * a1
        a2 = aba(model, data, config(q2), v2, u)
        q3, v3 = q + half * v2, dq + half * a2
        a3 = aba(model, data, config(q3), v3, u)
        q4, v4 = q + h * v3, dq + h * a3
        a4 = aba(model, data, config(q4), v4, u)
        q_out[:] = q + sixth * (dq + 2.0 * (v2 + v3) + v4)
        dq_out[:] = dq + sixth * (a1 + 2.0 * (a2 + a3) + a4)
        finite = np.all(np.isfinite(q_out)) and np.all(np.isfinite(dq_out))
        return float(np.abs(dq_out).max()) if finite else np.nan

    return step


def _rk4_compiled(robot: Robot, h: float) -> Callable[..., float]:
    model, data = robot.model, robot.data
    aba, stage, finish = pin.aba, kernels.rk4_stage, kernels.rk4_finish
    half = 0.5 * h
    q2, v2, q3, v3, q4, v4 = (np.zeros(robot.ndof) for _ in range(6))
    if robot.has_continuous_joints:
        config = robot.configuration_function()

        def evaluate(q: NDArray[np.float64], dq: NDArray[np.float64], u: NDArray[np.float64]) -> Any:
            return aba(model, data, config(q), dq, u)
    else:
        evaluate = functools.partial(aba, model, data)  # q is the configuration: no Python frame

    def step(
        q: NDArray[np.float64],
        dq: NDArray[np.float64],
        u: NDArray[np.float64],
        q_out: NDArray[np.float64],
        dq_out: NDArray[np.float64],
    ) -> float:
        a1 = evaluate(q, dq, u)
        stage(q, dq, dq, a1, half, q2, v2)
        a2 = evaluate(q2, v2, u)
        stage(q, dq, v2, a2, half, q3, v3)
        a3 = evaluate(q3, v3, u)
        stage(q, dq, v3, a3, h, q4, v4)
        a4 = evaluate(q4, v4, u)
        return finish(q, dq, v2, v3, v4, a1, a2, a3, a4, h, q_out, dq_out)

    return step


def _check_inputs(robot: Robot, controller: Controller, reference: Reference, disturbance: Disturbance | None) -> None:
    if not isinstance(robot, Robot):
        raise ParameterError("robot", type(robot).__name__, "pass the plant as a nasmc.Robot")
    if not isinstance(controller, Controller):
        raise ParameterError("controller", type(controller).__name__, "pass a nasmc controller")
    if not isinstance(reference, Reference):
        raise ParameterError("reference", type(reference).__name__, "pass a nasmc Reference (e.g. nasmc.Sinusoid)")
    n = robot.ndof
    if controller.robot.joint_names != robot.joint_names:
        raise DimensionError(
            "controller.robot",
            (n,),
            (controller.robot.ndof,),
            f"the controller's model has joints {controller.robot.joint_names}, the plant {robot.joint_names}",
        )
    if reference.ndof != n:
        raise DimensionError("reference", (n,), (reference.ndof,), f"one desired trajectory per joint of {robot.name}")
    if disturbance is not None:
        if not isinstance(disturbance, Disturbance):
            raise ParameterError("disturbance", type(disturbance).__name__, "pass a nasmc Disturbance or None")
        if disturbance.ndof != n:
            raise DimensionError("disturbance", (n,), (disturbance.ndof,), f"one torque per joint of {robot.name}")


def _check_start(robot: Robot, q0: NDArray[np.float64], strict: bool) -> None:
    limits = robot.limits
    outside = [
        f"{name} = {value:.4g} not in [{low:.4g}, {high:.4g}]"
        for name, value, low, high in zip(robot.joint_names, q0, limits.lower, limits.upper, strict=True)
        if not low <= value <= high
    ]
    if not outside:
        return
    message = f"the initial position is outside the joint limits of {robot.name}: {'; '.join(outside)}"
    if strict:
        raise ParameterError("q0", q0.tolist(), message + "; start inside the limits")
    warnings.warn(message + " (pass strict=True to refuse it)", JointLimitWarning, stacklevel=3)


class JointLimitWarning(NasmcWarning):
    """The initial state is outside the URDF's joint limits."""


def _measurement(
    sensor: Sensor | None, steps: int, n: int, q_log: NDArray[np.float64], dq_log: NDArray[np.float64]
) -> Callable[[int], tuple[NDArray[np.float64], NDArray[np.float64]]] | None:
    """The controller's view of step k, or None for a perfect sensor."""
    if sensor is None:
        return None
    position_noise, velocity_noise = sensor.noise(steps, n)
    resolution = sensor.resolution(n)
    delay = int(sensor.delay_steps)

    def measure(k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        sample = max(k - delay, 0)
        q = q_log[sample] + position_noise[sample]
        if resolution is not None:
            q = np.round(q / resolution) * resolution
        return q, dq_log[sample] + velocity_noise[sample]

    return measure


def _torque_limit(robot: Robot, limit: npt.ArrayLike | str | None) -> NDArray[np.float64] | None:
    if limit is None:
        return None
    if isinstance(limit, str):
        if limit != "urdf":
            raise ParameterError("torque_limit", limit, 'pass "urdf", one limit per joint [N·m], or None')
        values = robot.limits.effort
        if not np.all(np.isfinite(values)):
            missing = [name for name, v in zip(robot.joint_names, values, strict=True) if not np.isfinite(v)]
            raise ParameterError("torque_limit", limit, f"the URDF gives no effort limit for {', '.join(missing)}")
        return values
    values = np.broadcast_to(np.asarray(limit, dtype=float), (robot.ndof,)).copy()
    if not np.all(values > 0):
        raise ParameterError("torque_limit", values.tolist(), "limits must be positive [N·m]")
    return values


def _plant_changes(
    robot: Robot, changes: Sequence[tuple[float, Robot]], control_rate: float
) -> list[tuple[int, Robot]]:
    steps = []
    for when, other in changes:
        if not isinstance(other, Robot) or other.joint_names != robot.joint_names:
            raise ParameterError("plant_changes", when, "each change needs a Robot with the plant's joints")
        if not (np.isfinite(when) and when >= 0):
            raise ParameterError("plant_changes", when, "change times must be finite and >= 0 [s]")
        steps.append((round(when * control_rate), other))
    return sorted(steps, key=lambda item: item[0])


def _velocity_bound(robot: Robot, bound: float | None) -> float:
    if bound is not None:
        return positive_number("velocity_bound", bound)
    limits = robot.limits.velocity
    finite = limits[np.isfinite(limits)]
    return float(100.0 * finite.max()) if finite.size else 1000.0


def _divergence(
    robot: Robot,
    controller: Controller,
    t: float,
    q: NDArray[np.float64],
    dq: NDArray[np.float64],
    bound: float,
    control_rate: float,
    q_start: NDArray[np.float64],
) -> SimulationError:
    bad = ~np.isfinite(dq) | ~np.isfinite(q) | (np.abs(dq) > bound)
    joint = int(np.argmax(bad)) if bad.any() else int(np.argmax(np.abs(dq)))
    name = robot.joint_names[joint]
    what = (
        "became non-finite" if not np.isfinite(dq[joint]) else f"reached {abs(dq[joint]):.3g} rad/s (bound {bound:g})"
    )
    message = f"simulation diverged at t = {t:.6g} s: the velocity of {name} {what}. "
    rate = controller.closed_loop_rate(q_start)
    if rate is not None:
        product = rate / control_rate
        message += (
            f"Likely cause: the control rate {control_rate:g} Hz is too low for the gains: the fastest "
            f"closed-loop rate is {rate:.3g} 1/s, so rate × period = {product:.2f}; "
            f"use a control rate of at least {10 * rate:.3g} Hz or smaller gains"
        )
    else:
        message += "Likely cause: gains too high for the control rate; raise the control rate or lower the gains"
    return SimulationError(message, time=t, joint=name)


def _estimate_names(controller: Controller) -> list[str] | None:
    if controller.estimate is None:
        return None
    base = getattr(controller, "base", None)
    if base is not None:
        return list(base.names)
    names = controller.robot.parameter_names
    return names if len(names) == controller.estimate.shape[0] else None


def _version() -> str:
    from . import __version__

    return __version__
