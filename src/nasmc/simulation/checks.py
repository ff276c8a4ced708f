"""What :func:`nasmc.simulate` checks of the values user-supplied objects return, and when.

A reference, a disturbance and a sensor are evaluated on the run's whole time grid before the
loop, so their values are checked once (shape and finiteness, vectorised: well under a
millisecond for the paper's 200 000 steps). Inside the loop the state is checked every step
already (the divergence test catches NaN), and nasmc's own control laws check their torque
themselves (:mod:`nasmc.control.checks`); only a controller of another class gets a per-step
check of what its ``step`` returns, and pays for it. A non-finite torque of any law, which would
otherwise surface as a "diverged" state, is named as the controller's fault.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..common.validation import finite_number
from ..control.base import Controller
from ..errors import CallbackError, ParameterError
from ..signals.sensing import Sensor

#: Modules whose controllers check their own torque (no per-step check in the loop).
OWN_LAWS_PACKAGE = "nasmc.control."


def _describe(owner: object, method: str) -> str:
    return f"{type(owner).__name__}.{method}"


def checked_values(
    source: str, values: object, shape: tuple[int, ...], times: NDArray[np.float64]
) -> NDArray[np.float64]:
    """A float array of ``shape`` from what a user object returned, or a :class:`CallbackError`.

    Args:
        source: Who returned it, for the message (``"reference Sinusoid.evaluate"``).
        values: What it returned.
        shape: The shape it must have; its first axis runs along ``times``.
        times: The times of the rows [s], to say when the first bad value is.
    """
    if values is None or isinstance(values, str | bytes | dict):
        raise CallbackError(source, f"{type(values).__name__}, not an array of numbers", time=float(times[0]))
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise CallbackError(source, f"{type(values).__name__}, not an array of numbers", time=float(times[0])) from None
    if array.shape != shape:
        raise CallbackError(source, f"an array of shape {array.shape}, expected {shape}", time=float(times[0]))
    finite = np.isfinite(array)
    if not finite.all():
        row = int(np.argmax(~finite.reshape(shape[0], -1).all(axis=1))) if times.shape[0] == shape[0] else 0
        raise CallbackError(source, "NaN or infinite values", time=float(times[row]))
    return array


def evaluated_reference(reference: Any, times: NDArray[np.float64], n: int) -> tuple[NDArray[np.float64], ...]:
    """q_d, dq_d, ddq_d on the time grid, each checked to be (steps, n) and finite."""
    source = f"reference {_describe(reference, 'evaluate')}"
    values = reference.evaluate(times)
    if not isinstance(values, tuple | list) or len(values) != 3:
        raise CallbackError(source, f"{type(values).__name__}, expected a tuple (q_d, dq_d, ddq_d)")
    return tuple(
        checked_values(f"{source} ({name})", value, (times.shape[0], n), times)
        for name, value in zip(("q_d", "dq_d", "ddq_d"), values, strict=True)
    )


def evaluated_disturbance(disturbance: Any, times: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """τ_d on the RK4 time grid, checked to be (len(times), n) and finite; zeros without one."""
    if disturbance is None:
        return np.zeros((times.shape[0], n))
    values = disturbance.torque(times)
    return checked_values(f"disturbance {_describe(disturbance, 'torque')}", values, (times.shape[0], n), times)


def checked_noise(sensor: Any, steps: int, n: int, control_rate: float) -> None:
    """Refuse a sensor that is not a :class:`Sensor`, or whose noise or resolution is unusable."""
    if not isinstance(sensor, Sensor):
        raise ParameterError("sensor", type(sensor).__name__, "pass a nasmc.Sensor or None")
    times = np.arange(steps) / control_rate
    position, velocity = sensor.noise(steps, n)
    checked_values(f"sensor {_describe(sensor, 'noise')} (position)", position, (steps, n), times)
    checked_values(f"sensor {_describe(sensor, 'noise')} (velocity)", velocity, (steps, n), times)
    resolution = sensor.resolution(n)
    if resolution is not None:
        checked_values(f"sensor {_describe(sensor, 'resolution')}", resolution, (n,), times)


def controller_step(controller: Controller, control_rate: float) -> Callable[..., NDArray[np.float64]]:
    """The function the loop calls each period: the law's own ``step``, or a checked one.

    A controller of another class than nasmc's laws gets a wrapper that checks what ``step``
    returns (an array of n finite numbers) and names the time of the first bad value.
    """
    if type(controller).__module__.startswith(OWN_LAWS_PACKAGE):
        return controller.step
    step, n, calls = controller.step, controller.robot.ndof, [0]
    source = f"controller {_describe(controller, 'step')}"
    _check_state(controller, n, source)

    def checked(*arguments: Any) -> NDArray[np.float64]:
        time = calls[0] / control_rate
        calls[0] += 1
        tau = step(*arguments)
        return checked_values(source, tau, (n,), np.array([time]))

    return checked


def _check_state(controller: Controller, n: int, source: str) -> None:
    """The estimate and the sliding variable the loop logs: None or vectors of a fixed length."""
    estimate, eta = controller.estimate, controller.sliding_variable
    if estimate is not None and np.ndim(estimate) != 1:
        raise CallbackError(f"{source[:-5]}.estimate", f"an array of shape {np.shape(estimate)}, expected a vector")
    if eta is not None and np.shape(eta) != (n,):
        raise CallbackError(f"{source[:-5]}.sliding_variable", f"an array of shape {np.shape(eta)}, expected ({n},)")


def non_finite_torque(controller: Controller, tau: NDArray[np.float64], time: float) -> CallbackError | None:
    """The error to raise when a run 'diverges' because the torque itself was not finite, or None."""
    if np.all(np.isfinite(tau)):
        return None
    return CallbackError(f"controller {controller.name}", "a non-finite torque (its gains or θ̂ overflow)", time=time)


def check_options(plant_changes: object, progress: object, meta: object, strict: object) -> None:
    """Refuse options of :func:`nasmc.simulate` of the wrong type, naming them.

    Raises:
        ParameterError: ``plant_changes`` not a list of (time [s], Robot) pairs with finite times,
            ``progress`` not callable, ``meta`` not a mapping, ``strict`` not a boolean.
    """
    from ..model.robot import Robot

    if not isinstance(plant_changes, list | tuple):
        raise ParameterError("plant_changes", type(plant_changes).__name__, "give a list of (time [s], Robot) pairs")
    for change in plant_changes:
        if not (isinstance(change, list | tuple) and len(change) == 2 and isinstance(change[1], Robot)):
            raise ParameterError("plant_changes", change, "each change is a (time [s], Robot) pair")
        finite_number("plant_changes time", change[0])
    if progress is not None and not callable(progress):
        raise ParameterError("progress", type(progress).__name__, "pass a function of the completed fraction, or None")
    if meta is not None and not isinstance(meta, Mapping):
        raise ParameterError("meta", type(meta).__name__, "pass a dict of JSON-ready values, or None")
    if not isinstance(strict, bool | np.bool_):
        raise ParameterError("strict", strict, "pass True or False")
