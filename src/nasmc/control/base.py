"""The controller interface every control law of nasmc implements."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..errors import DimensionError, NonFiniteError, ParameterError
from ..model.robot import Robot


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


def sliding_terms(
    q: NDArray[np.float64],
    dq: NDArray[np.float64],
    q_d: NDArray[np.float64],
    dq_d: NDArray[np.float64],
    ddq_d: NDArray[np.float64],
    sigma: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The sliding variable and the reference motion of the sliding-mode family.

    With Δq = q_d − q: η = Δq̇ + σ Δq (Eq. 3), q̇_r = q̇_d + σ Δq and q̈_r = q̈_d + σ Δq̇ (Eq. 11).

    Returns:
        η [rad/s], q̇_r [rad/s] and q̈_r [rad/s²], each of shape (ndof,).
    """
    error = q_d - q
    error_rate = dq_d - dq
    return error_rate + sigma * error, dq_d + sigma * error, ddq_d + sigma * error_rate


def sliding_rate(robot: Robot, q: NDArray[np.float64], K1: NDArray[np.float64]) -> float:
    """Largest eigenvalue of M(q)⁻¹ K1: the fastest decay rate of η under K1 η [1/s]."""
    mass = robot.mass_matrix(q)
    return float(np.max(np.real(np.linalg.eigvals(np.linalg.solve(mass, np.diag(K1))))))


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
    forms = f"a number, {n} values, or a diagonal {n}×{n} matrix"
    try:
        given = np.asarray(value)
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(argument, _shown(value), f"expected {forms}") from None
    if given.dtype.kind in "bcUSV" or (given.dtype.kind == "O" and any(_not_a_number(x) for x in given.flat)):
        kind = _KINDS.get(given.dtype.kind, "other objects")
        raise ParameterError(argument, _shown(value), f"expected {forms} of real numbers, not {kind}")
    if array.ndim == 2:
        if array.shape != (n, n):
            raise DimensionError(argument, (n, n), array.shape, f"a gain matrix is square: give {forms}")
        if not np.all(np.isfinite(array)):
            raise NonFiniteError(argument)
        off_diagonal = np.abs(array - np.diag(np.diag(array)))
        if np.any(off_diagonal):
            i, j = np.unravel_index(int(np.argmax(off_diagonal)), array.shape)
            raise ParameterError(
                argument,
                _shown(array),
                f"a gain matrix must be diagonal, but entry [{i}, {j}] is {array[i, j]:g}; pass its diagonal "
                f"({n} values)",
            )
        array = np.diag(array).copy()
    elif array.ndim == 0:
        array = np.full(n, float(array))
    elif array.shape != (n,):
        raise DimensionError(argument, (n,), array.shape, f"give {forms}")
    else:
        array = array.copy()
    if not np.all(np.isfinite(array)):
        raise NonFiniteError(argument)
    bad = array < 0 if allow_zero else array <= 0
    if np.any(bad):
        entries = np.flatnonzero(bad).tolist()
        if np.ndim(value) == 0 or len(entries) == n:
            where = ""
        else:
            shown = ", ".join(str(k) for k in entries[:6]) + (", ..." if len(entries) > 6 else "")
            where = f"; entr{'ies' if len(entries) > 1 else 'y'} {shown} {'are' if len(entries) > 1 else 'is'} not"
        requirement = (
            "every entry must be >= 0 (0 switches the term off)"
            if allow_zero
            else "every entry must be > 0 (a positive-definite gain)"
        )
        raise ParameterError(argument, _shown(value), requirement + where)
    return array


# Kinds of NumPy arrays that are not real numbers, for messages.
_KINDS = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "text", "V": "raw bytes", "O": "None or objects"}


class _Abbreviated(str):
    """A summary of a large array, shown without quotes in messages."""

    __slots__ = ()

    def __repr__(self) -> str:
        return str(self)


def _shown(value: object) -> object:
    """The value as a message shows it: a number, a short list, or a summary of a large array."""
    try:
        if np.asarray(value).dtype.kind not in "iuf":
            return value
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return value
    if array.ndim == 0:
        return float(array)
    if array.size <= 12:
        return array.tolist()
    return _Abbreviated(np.array2string(array, threshold=6, edgeitems=2, separator=", ").replace("\n", ""))


def _not_a_number(item: object) -> bool:
    return item is None or isinstance(item, str | bytes | bool | np.bool_ | complex)
