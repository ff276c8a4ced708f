"""Compiled arithmetic of the control step and of RK4, with numba when it is installed.

Pinocchio computes every dynamic quantity; what is left per control step is a few dozen small
vector operations, each costing ~0.3–1 µs in NumPy from Python. These kernels fuse them into
single compiled calls. They compute exactly the same formulas as the plain NumPy code of
:class:`nasmc.AdaptiveSlidingMode` and :func:`nasmc.simulate` (a test checks the trajectories
agree to 1e-9), which stays the readable reference and the path used without numba.

Set the environment variable ``NASMC_NO_NUMBA=1`` (or call :func:`set_enabled`) to use the
plain path.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
from numpy.typing import NDArray

Vector = NDArray[np.float64]
Matrix = NDArray[np.float64]

try:  # numba is a dependency, but nasmc works (slower) without it
    import numba
except ImportError:  # pragma: no cover - exercised only where numba is missing
    numba = None

#: Errors numba raises for arguments it cannot compile for (callers fall back to the plain path).
ARGUMENT_ERRORS: tuple[type[Exception], ...] = (TypeError, ValueError)
if numba is not None:
    ARGUMENT_ERRORS += (numba.core.errors.TypingError,)

#: Codes of the switching functions inside the kernels.
SWITCH_CODES = {"sign": 0, "sat": 1, "tanh": 2}

_enabled = numba is not None and os.environ.get("NASMC_NO_NUMBA", "") in ("", "0")


def available() -> bool:
    """True when numba is installed."""
    return numba is not None


def enabled() -> bool:
    """True when the compiled kernels are in use."""
    return _enabled


def set_enabled(value: bool) -> None:
    """Use (True) or bypass (False) the compiled kernels; True needs numba."""
    global _enabled
    _enabled = bool(value) and numba is not None


@contextmanager
def plain() -> Iterator[None]:
    """A context in which the plain NumPy path is used."""
    previous = _enabled
    set_enabled(False)
    try:
        yield
    finally:
        set_enabled(previous)


def _jit(function: Callable[..., Any]) -> Callable[..., Any]:
    if numba is None:
        return function
    return numba.njit(cache=True)(function)  # nogil would cost ~50 ns per call


@_jit
def sliding_prepare(
    q: Vector,
    dq: Vector,
    q_d: Vector,
    dq_d: Vector,
    ddq_d: Vector,
    sigma: Vector,
    first_velocity: Vector,
    second_velocity: Vector,
    ddq_r: Vector,
    eta: Vector,
) -> None:
    """η (Eq. 3), ddq_r, and the two velocities of the polarised regressor, into the given buffers.

    With Δq = q_d − q and dq_r = dq_d + σΔq: first = ¾ dq + ¼ dq_r, second = 3/2 dq − ½ dq_r
    (see :meth:`nasmc.Robot.regressor`).
    """
    for i in range(q.shape[0]):
        error = q_d[i] - q[i]
        error_rate = dq_d[i] - dq[i]
        eta[i] = error_rate + sigma[i] * error
        dq_r = dq_d[i] + sigma[i] * error
        ddq_r[i] = ddq_d[i] + sigma[i] * error_rate
        first_velocity[i] = 0.75 * dq[i] + 0.25 * dq_r
        second_velocity[i] = 1.5 * dq[i] - 0.5 * dq_r


@_jit
def sliding_finish(
    first: Matrix,
    second: Matrix,
    columns: NDArray[np.int64],
    theta: Vector,
    adaptation: Matrix,
    K1: Vector,
    K2: Vector,
    decay: float,
    eta: Vector,
    switching: int,
    boundary: float,
    tau: Vector,
) -> None:
    """τ = Y θ̂ + K1 η + K2 s(η) (Eq. 13), then θ̂ += T Λ ⊙ Yᵀ η − decay (θ̂ − θ̂(0)), clipped to its bounds.

    Y = (4 first − second) / 3.

    Args:
        first: Pinocchio's regressor at the first polarised velocity, (ndof, 10·bodies).
        second: Pinocchio's regressor at the second polarised velocity, (ndof, 10·bodies).
        columns: Columns of Y that are adapted (all, or the base ones).
        theta: The estimate θ̂, updated in place.
        adaptation: Rows T·Λ, θ̂(0) (the leakage's target), lower and upper bounds of θ̂ (±inf for
            none), one column per adapted parameter.
        K1: Feedback gain per joint.
        K2: Switching gain per joint.
        decay: T · ν, the leakage per period.
        eta: The sliding variable η.
        switching: 0 sign, 1 saturation, 2 tanh.
        boundary: Width of the boundary layer (unused for sign).
        tau: Output torque.
    """
    n = eta.shape[0]
    for i in range(n):
        tau[i] = 0.0
    for j in range(columns.shape[0]):
        column = columns[j]
        theta_j = theta[j]
        projection = 0.0
        for i in range(n):
            y = (4.0 / 3.0) * first[i, column] - (1.0 / 3.0) * second[i, column]
            tau[i] += y * theta_j
            projection += y * eta[i]
        updated = theta_j + (adaptation[0, j] * projection - decay * (theta_j - adaptation[1, j]))
        theta[j] = min(max(updated, adaptation[2, j]), adaptation[3, j])
    for i in range(n):
        value = eta[i]
        if switching == 0:
            switch = 1.0 if value > 0.0 else (-1.0 if value < 0.0 else 0.0)
        elif switching == 1:
            switch = min(1.0, max(-1.0, value / boundary))
        else:
            switch = np.tanh(value / boundary)
        tau[i] += K1[i] * value + K2[i] * switch


@_jit
def rk4_stage(
    q: Vector, dq: Vector, velocity: Vector, acceleration: Vector, step: float, q_out: Vector, dq_out: Vector
) -> None:
    """An intermediate RK4 state: q_out = q + step · velocity, dq_out = dq + step · acceleration."""
    for i in range(q.shape[0]):
        q_out[i] = q[i] + step * velocity[i]
        dq_out[i] = dq[i] + step * acceleration[i]


@_jit
def rk4_finish(
    q: Vector,
    dq: Vector,
    v2: Vector,
    v3: Vector,
    v4: Vector,
    a1: Vector,
    a2: Vector,
    a3: Vector,
    a4: Vector,
    h: float,
    q_out: Vector,
    dq_out: Vector,
) -> float:
    """The RK4 update into q_out, dq_out; returns max |dq_out|, or nan when a value is not finite."""
    sixth = h / 6.0
    largest = 0.0
    finite = True
    for i in range(q.shape[0]):
        position = q[i] + sixth * (dq[i] + 2.0 * (v2[i] + v3[i]) + v4[i])
        velocity = dq[i] + sixth * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])
        q_out[i] = position
        dq_out[i] = velocity
        finite = finite and np.isfinite(position) and np.isfinite(velocity)
        largest = max(largest, abs(velocity))
    return largest if finite else np.nan


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel now, outside any timed region."""
    if not _enabled:
        return
    vector, matrix, columns = np.zeros(2), np.zeros((2, 3)), np.arange(3)
    sliding_prepare(
        vector, vector, vector, vector, vector, vector, vector.copy(), vector.copy(), vector.copy(), vector.copy()
    )
    sliding_finish(
        matrix, matrix, columns, np.zeros(3), np.zeros((4, 3)), vector, vector, 0.0, vector, 0, 1.0, vector.copy()
    )
    rk4_stage(vector, vector, vector, vector, 0.1, vector.copy(), vector.copy())
    rk4_finish(
        vector, vector, vector, vector, vector, vector, vector, vector, vector, 0.1, vector.copy(), vector.copy()
    )
