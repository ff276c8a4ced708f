"""Desired joint trajectories q_d(t), with analytic velocity and acceleration.

A reference is evaluated on a whole time grid at once (vectorised), so the simulator computes it
once per run and not once per control step.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..common.validation import as_times, finite_number, per_joint
from ..errors import DimensionError, NonFiniteError, ParameterError


class Reference(ABC):
    """A desired trajectory for every degree of freedom."""

    @property
    @abstractmethod
    def ndof(self) -> int:
        """Number of degrees of freedom the reference is for."""

    @abstractmethod
    def evaluate(self, times: npt.ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Desired position, velocity and acceleration at the given times.

        Args:
            times: Times, shape (N,) [s].

        Returns:
            q_d, dq_d, ddq_d, each of shape (N, ndof) [rad, rad/s, rad/s²].
        """

    def __call__(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Desired position, velocity and acceleration at one time t [s], each of shape (ndof,)."""
        q, dq, ddq = self.evaluate(np.array([finite_number("t", t)]))
        return q[0], dq[0], ddq[0]


class Sinusoid(Reference):
    """q_d,i(t) = offset_i + amplitude_i · sin(ω_i t + phase_i) · exp(−decay_i t), per joint.

    With ``decay`` = 0 a plain sinusoid. The paper's Eq. 21 is this form (see
    :func:`nasmc.paper.reference`).
    """

    def __init__(
        self,
        amplitude: npt.ArrayLike,
        angular_frequency: npt.ArrayLike,
        phase: npt.ArrayLike = 0.0,
        offset: npt.ArrayLike = 0.0,
        decay: npt.ArrayLike = 0.0,
    ) -> None:
        """Build the reference.

        Each argument is a scalar (the same for every joint) or one value per joint; the number of
        joints is the longest argument's length.

        Args:
            amplitude: Amplitude per joint [rad or m].
            angular_frequency: ω per joint [rad/s].
            phase: Phase per joint [rad].
            offset: Centre of the motion per joint [rad or m].
            decay: Exponential decay rate per joint [1/s]; 0 for none.
        """
        values = {
            "amplitude": amplitude,
            "angular_frequency": angular_frequency,
            "phase": phase,
            "offset": offset,
            "decay": decay,
        }
        n = max(np.size(value) for value in values.values())  # scalars apply to every joint
        self.amplitude = per_joint("amplitude", amplitude, n)
        self.angular_frequency = per_joint("angular_frequency", angular_frequency, n)
        self.phase = per_joint("phase", phase, n)
        self.offset = per_joint("offset", offset, n)
        self.decay = per_joint("decay", decay, n)
        if np.any(self.decay < 0):
            raise ParameterError("decay", self.decay.tolist(), "a decay rate is >= 0 [1/s] (a negative one grows)")

    @property
    def ndof(self) -> int:
        """Number of degrees of freedom."""
        return self.amplitude.shape[0]

    def evaluate(self, times: npt.ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """q_d, dq_d, ddq_d at the given times, each (N, ndof); derivatives in closed form."""
        t = as_times("times", times)[:, None]
        w, lam = self.angular_frequency, self.decay
        envelope = self.amplitude * np.exp(-lam * t)
        angle = w * t + self.phase
        s, c = np.sin(angle), np.cos(angle)
        q = self.offset + envelope * s
        dq = envelope * (w * c - lam * s)
        ddq = envelope * ((lam**2 - w**2) * s - 2.0 * lam * w * c)
        return q, dq, ddq


class QuinticPath(Reference):
    """A smooth path through joint-space waypoints at given times, one quintic per segment.

    At each waypoint the acceleration is zero and the velocity is the mean of the slopes of the
    two segments around it, or zero where they differ in sign (the joint turns back there) and at
    the ends. Position, velocity and acceleration are therefore continuous. Before the first time
    and after the last, the path holds its end waypoints.
    """

    def __init__(self, waypoints: npt.ArrayLike, times: npt.ArrayLike) -> None:
        """Build the path.

        Args:
            waypoints: Positions, shape (K, ndof) [rad or m], K ≥ 2.
            times: Strictly increasing times of the waypoints, shape (K,) [s].
        """
        points = _finite("waypoints", waypoints)
        stamps = _finite("times", times)
        if points.ndim != 2 or points.shape[0] < 2:
            raise DimensionError("waypoints", (-1, -1), points.shape, "give at least two rows, one column per joint")
        if stamps.shape != (points.shape[0],):
            raise DimensionError("times", (points.shape[0],), stamps.shape, "one time per waypoint")
        if np.any(np.diff(stamps) <= 0):
            raise ParameterError("times", stamps.tolist(), "waypoint times must be strictly increasing")
        self.waypoints = points
        self.times = stamps
        slopes = np.diff(points, axis=0) / np.diff(stamps)[:, None]
        velocities = np.zeros_like(points)
        same_sign = np.sign(slopes[:-1]) == np.sign(slopes[1:])
        velocities[1:-1] = np.where(same_sign, 0.5 * (slopes[:-1] + slopes[1:]), 0.0)
        self._velocities = velocities

    @property
    def ndof(self) -> int:
        """Number of degrees of freedom."""
        return self.waypoints.shape[1]

    def evaluate(self, times: npt.ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """q_d, dq_d, ddq_d at the given times, each (N, ndof)."""
        t = np.clip(as_times("times", times), self.times[0], self.times[-1])
        segment = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        t0, t1 = self.times[segment], self.times[segment + 1]
        duration = (t1 - t0)[:, None]
        s = ((t - t0)[:, None]) / duration
        p0, p1 = self.waypoints[segment], self.waypoints[segment + 1]
        v0, v1 = self._velocities[segment] * duration, self._velocities[segment + 1] * duration
        # Quintic Hermite basis with zero end accelerations, in normalised time s ∈ [0, 1].
        s2, s3, s4, s5 = s**2, s**3, s**4, s**5
        h00 = 1 - 10 * s3 + 15 * s4 - 6 * s5
        h10 = s - 6 * s3 + 8 * s4 - 3 * s5
        h01 = 10 * s3 - 15 * s4 + 6 * s5
        h11 = -4 * s3 + 7 * s4 - 3 * s5
        d00 = -30 * s2 + 60 * s3 - 30 * s4
        d10 = 1 - 18 * s2 + 32 * s3 - 15 * s4
        d11 = -12 * s2 + 28 * s3 - 15 * s4
        a00 = -60 * s + 180 * s2 - 120 * s3
        a10 = -36 * s + 96 * s2 - 60 * s3
        a11 = -24 * s + 84 * s2 - 60 * s3
        q = h00 * p0 + h10 * v0 + h01 * p1 + h11 * v1
        dq = (d00 * p0 + d10 * v0 - d00 * p1 + d11 * v1) / duration
        ddq = (a00 * p0 + a10 * v0 - a00 * p1 + a11 * v1) / duration**2
        outside = (np.asarray(times, dtype=float) < self.times[0]) | (np.asarray(times, dtype=float) > self.times[-1])
        dq[outside] = 0.0
        ddq[outside] = 0.0
        return q, dq, ddq


class ConstantReference(Reference):
    """Hold a fixed joint position (a regulation task)."""

    def __init__(self, position: npt.ArrayLike) -> None:
        """Build the reference.

        Args:
            position: The position to hold, shape (ndof,) [rad or m].
        """
        self.position = np.atleast_1d(_finite("position", position))

    @property
    def ndof(self) -> int:
        """Number of degrees of freedom."""
        return self.position.shape[0]

    def evaluate(self, times: npt.ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The constant position and zero derivatives, each (N, ndof)."""
        n = as_times("times", times).shape[0]
        q = np.tile(self.position, (n, 1))
        return q, np.zeros_like(q), np.zeros_like(q)


def _finite(argument: str, value: npt.ArrayLike) -> NDArray[np.float64]:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(argument, value, "expected numbers") from None
    if not np.all(np.isfinite(array)):
        raise NonFiniteError(argument)
    return array
