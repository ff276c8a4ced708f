"""The controller interface every control law of nasmc implements."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..errors import DimensionError, NonFiniteError, ParameterError
from ..robot import Robot


class Controller(ABC):
    """A digital joint-torque controller that tracks a reference.

    The simulator calls :meth:`step` once per control period with the measured state and the
    reference at that instant; the torque it returns is held until the next call (zero-order
    hold). A controller owns its internal state (e.g. a parameter estimate), which
    :meth:`reset` returns to its initial value.

    Attributes:
        robot: The model the controller believes in (its nominal model, not the plant).
        name: A short name for tables and files.
    """

    name: str = "controller"

    def __init__(self, robot: Robot) -> None:
        """Attach the controller to its nominal model."""
        if not isinstance(robot, Robot):
            raise ParameterError("robot", type(robot).__name__, "pass a nasmc.Robot (the controller's model)")
        self.robot = robot

    @abstractmethod
    def step(
        self,
        q: NDArray[np.float64],
        dq: NDArray[np.float64],
        q_d: NDArray[np.float64],
        dq_d: NDArray[np.float64],
        ddq_d: NDArray[np.float64],
        period: float,
    ) -> NDArray[np.float64]:
        """One control period: the torque to apply, and the update of the internal state.

        Args:
            q: Measured joint positions, shape (ndof,) [rad].
            dq: Measured joint velocities, shape (ndof,) [rad/s].
            q_d: Desired positions, shape (ndof,) [rad].
            dq_d: Desired velocities, shape (ndof,) [rad/s].
            ddq_d: Desired accelerations, shape (ndof,) [rad/s²].
            period: The control period [s], over which the internal state is integrated.

        Returns:
            Joint torques τ, shape (ndof,) [N·m]. The array may be reused by the next call.
        """

    def reset(self) -> None:  # noqa: B027 (stateless controllers need nothing)
        """Return the internal state to its initial value."""

    @property
    def estimate(self) -> NDArray[np.float64] | None:
        """The current parameter estimate θ̂, or None for a controller that estimates nothing."""
        return None

    @property
    def sliding_variable(self) -> NDArray[np.float64] | None:
        """η = Δq̇ + σ Δq of the last step (Eq. 3), or None for a controller without one."""
        return None

    def settings(self) -> dict[str, object]:
        """The controller's gains and options as JSON-ready values, for saved results."""
        return {}

    def closed_loop_rate(self, q: NDArray[np.float64]) -> float | None:
        """The fastest closed-loop rate at q [1/s], for advice on the control rate, or None."""
        return None


def gain_vector(argument: str, value: npt.ArrayLike, n: int, *, allow_zero: bool = False) -> NDArray[np.float64]:
    """A diagonal gain as a vector of n entries, from a scalar, a vector or a diagonal matrix.

    Args:
        argument: The gain's name, for messages.
        value: A scalar, n values, or an n×n diagonal matrix.
        n: The number of entries.
        allow_zero: Accept zero entries (a gain that switches a term off).

    Returns:
        The diagonal, shape (n,).

    Raises:
        DimensionError, NonFiniteError, ParameterError: With the argument, the value and the fix.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(argument, value, "expected a number, one per joint, or a diagonal matrix") from None
    if array.ndim == 2:
        if array.shape != (n, n):
            raise DimensionError(argument, (n, n), array.shape, "a gain matrix is square, one row per entry")
        if np.any(array - np.diag(np.diag(array))):
            raise ParameterError(argument, array.tolist(), "a gain matrix must be diagonal; pass its diagonal")
        array = np.diag(array).copy()
    elif array.ndim == 0:
        array = np.full(n, float(array))
    elif array.shape != (n,):
        raise DimensionError(argument, (n,), array.shape, "give a scalar or one value per entry")
    else:
        array = array.copy()
    if not np.all(np.isfinite(array)):
        raise NonFiniteError(argument)
    if allow_zero:
        if np.any(array < 0):
            raise ParameterError(argument, array.tolist(), "must be >= 0 (0 switches the term off)")
    elif np.any(array <= 0):
        raise ParameterError(argument, array.tolist(), "must be positive (positive definite)")
    return array
