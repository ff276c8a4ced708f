"""The error a diverged run raises: when, which joint, and the likely cause."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..control.base import Controller
from ..errors import SimulationError
from ..model.robot import Robot
from .diagnosis import RunSeen, diagnose


def divergence_error(
    robot: Robot,
    controller: Controller,
    t: float,
    q: NDArray[np.float64],
    dq: NDArray[np.float64],
    bound: float,
    control_rate: float,
    q_start: NDArray[np.float64],
    seen: RunSeen | None = None,
) -> SimulationError:
    """The :class:`SimulationError` of a run whose state left the bound at time ``t`` [s].

    With ``seen`` (what the run showed), the cause and its remedy come from
    :func:`nasmc.simulation.diagnosis.diagnose`.
    """
    bad = ~np.isfinite(dq) | ~np.isfinite(q) | (np.abs(dq) > bound)
    joint = int(np.argmax(bad)) if bad.any() else int(np.argmax(np.abs(dq)))
    name = robot.joint_names[joint]
    what = (
        "became non-finite" if not np.isfinite(dq[joint]) else f"reached {abs(dq[joint]):.3g} rad/s (bound {bound:g})"
    )
    message = f"simulation diverged at t = {t:.6g} s: the velocity of {name} {what}. "
    if seen is not None:
        cause, text, remedy = diagnose(seen)
        return SimulationError(
            message + f"Likely cause ({cause}): {text}", time=t, joint=name, cause=cause, remedy=remedy
        )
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
