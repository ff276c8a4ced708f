"""What the controller measures: joint positions and velocities with the faults of real sensors.

A :class:`Sensor` turns the plant's true state into the controller's measurement: Gaussian noise on
q and dq (seeded), encoder quantisation of q, and a delay of whole control periods. The result of a
run records the true state; the measurement is what the controller saw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from ..common.validation import per_joint, whole_number
from ..errors import NonFiniteError, ParameterError


@dataclass(frozen=True)
class Sensor:
    """Measurement faults.

    Attributes:
        position_noise: Standard deviation of the noise on q per joint (or one for all) [rad].
        velocity_noise: Standard deviation of the noise on dq per joint (or one for all) [rad/s].
        encoder_resolution: Quantisation step of q [rad] (e.g. 2π / 2¹⁴ for a 14-bit encoder), or
            None for none. The measured q is the nearest multiple of it.
        delay_steps: Whole control periods between sampling and the controller seeing the sample
            (1 = a one-sample delay); before the first sample arrives, the controller sees the
            initial state.
        seed: Seed of the noise; the same seed gives the same noise.
    """

    position_noise: npt.ArrayLike = 0.0
    velocity_noise: npt.ArrayLike = 0.0
    encoder_resolution: npt.ArrayLike | None = None
    delay_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_noise", "velocity_noise"):
            value = _numbers(name, getattr(self, name))
            if not np.all(np.isfinite(value)):
                raise NonFiniteError(name)
            if np.any(value < 0):
                raise ParameterError(name, value.tolist(), "a standard deviation must be >= 0")
        if self.encoder_resolution is not None:
            value = _numbers("encoder_resolution", self.encoder_resolution)
            if not (np.all(np.isfinite(value)) and np.all(value > 0)):
                raise ParameterError("encoder_resolution", value.tolist(), "use a positive step [rad], or None")
        if not isinstance(self.delay_steps, int | np.integer) or self.delay_steps < 0:
            raise ParameterError("delay_steps", self.delay_steps, "use a whole number of control periods >= 0")
        whole_number("seed", self.seed)

    def noise(self, steps: int, ndof: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The noise added at each step, each of shape (steps, ndof) [rad, rad/s]."""
        rng = np.random.default_rng(self.seed)
        position = per_joint("position_noise", self.position_noise, ndof)
        velocity = per_joint("velocity_noise", self.velocity_noise, ndof)
        return rng.standard_normal((steps, ndof)) * position, rng.standard_normal((steps, ndof)) * velocity

    def resolution(self, ndof: int) -> NDArray[np.float64] | None:
        """The quantisation step per joint [rad], or None."""
        if self.encoder_resolution is None:
            return None
        return per_joint("encoder_resolution", self.encoder_resolution, ndof)

    def settings(self) -> dict[str, object]:
        """The sensor as JSON-ready values."""

        def plain(value: object) -> object:
            return None if value is None else np.asarray(value, dtype=float).tolist()

        return {
            "position_noise": plain(self.position_noise),
            "velocity_noise": plain(self.velocity_noise),
            "encoder_resolution": plain(self.encoder_resolution),
            "delay_steps": int(self.delay_steps),
            "seed": int(self.seed),
        }


def _numbers(name: str, value: object) -> NDArray[np.float64]:
    """A number or an array of numbers, or a ParameterError naming the argument."""
    if value is None or isinstance(value, str | bytes | bool):
        raise ParameterError(name, value, "expected a number or one number per joint")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(name, value, "expected a number or one number per joint") from None
