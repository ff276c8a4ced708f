"""Matplotlib views of a :class:`nasmc.Result`, in the manner of the paper's Figures 2–5.

Every function reads a result and returns a new figure; nothing is re-simulated.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..common.output import atomic_write
from ..errors import UnknownNameError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .result import Result

KINDS = ("tracking", "error", "torque", "disturbance", "estimate")


def _figure(rows: int, title: str) -> tuple[Figure, list]:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8.0, 2.2 * rows + 0.6), layout="constrained")
    axes = figure.subplots(rows, 1, sharex=True, squeeze=False)[:, 0]
    figure.suptitle(title)
    return figure, list(axes)


def _scale(result: Result) -> tuple[NDArray[np.float64], list[str]]:
    kinds = result.meta.get("joint_kinds") or ["revolute"] * result.ndof
    scale = np.array([1000.0 if k == "prismatic" else 180.0 / np.pi for k in kinds])
    return scale, ["mm" if k == "prismatic" else "deg" for k in kinds]


def tracking(result: Result) -> Figure:
    """Desired and actual position of every joint (the paper's Figure 4)."""
    scale, units = _scale(result)
    figure, axes = _figure(result.ndof, "Desired and actual joint positions")
    for i, axis in enumerate(axes):
        axis.plot(result.t, result.q_des[:, i] * scale[i], "--", color="tab:orange", label="desired $q_d$")
        axis.plot(result.t, result.q[:, i] * scale[i], color="tab:blue", lw=1.0, label="actual $q$")
        axis.set_ylabel(f"{result.joint_names[i]} [{units[i]}]")
        axis.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("time [s]")
    return figure


def error(result: Result) -> Figure:
    """Tracking error Δq = q_d − q of every joint (the paper's Figure 5)."""
    scale, units = _scale(result)
    figure, axes = _figure(result.ndof, "Tracking error $\\Delta q = q_d - q$")
    for i, axis in enumerate(axes):
        axis.plot(result.t, result.error[:, i] * scale[i], color="tab:red", lw=0.8)
        axis.set_ylabel(f"{result.joint_names[i]} [{units[i]}]")
        axis.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return figure


def torque(result: Result) -> Figure:
    """Controller torque of every joint (the paper's Figure 3)."""
    figure, axes = _figure(result.ndof, "Input torques $\\tau$")
    for i, axis in enumerate(axes):
        axis.plot(result.t, result.tau[:, i], color="tab:green", lw=0.4)
        axis.set_ylabel(f"{result.joint_names[i]} [N·m]")
        axis.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    return figure


def disturbance(result: Result, components: Mapping[str, NDArray[np.float64]] | None = None) -> Figure:
    """Disturbance torques: each component and their sum, one column per joint (the paper's Figure 2).

    Args:
        result: The run.
        components: Named parts of the disturbance, each (N, ndof) [N·m], e.g. vibration and
            payload; their sum is the result's disturbance.
    """
    from matplotlib.figure import Figure

    parts = dict(components or {})
    parts["total τ_d"] = result.disturbance
    rows, columns = len(parts), result.ndof
    figure = Figure(figsize=(4.0 * columns + 0.5, 1.9 * rows + 0.6), layout="constrained")
    axes = figure.subplots(rows, columns, sharex=True, sharey="row", squeeze=False)
    figure.suptitle("Disturbance torques (the plant gets $\\tau - \\tau_d$)")
    for row, (name, values) in enumerate(parts.items()):
        for joint in range(columns):
            axis = axes[row, joint]
            axis.step(result.t, values[:, joint], where="post", lw=0.7, color="black" if row == rows - 1 else None)
            axis.grid(alpha=0.3)
            if joint == 0:
                axis.set_ylabel(f"{name} [N·m]")
            if row == 0:
                axis.set_title(result.joint_names[joint])
    for joint in range(columns):
        axes[-1, joint].set_xlabel("time [s]")
    return figure


def estimate(result: Result) -> Figure:
    """The parameter estimate θ̂ over time (every adapted parameter that moves)."""
    figure, (axis,) = _figure(1, "Parameter estimate $\\hat\\theta$")
    if result.theta_hat is not None:
        names = result.meta.get("parameter_names") or [str(i) for i in range(result.theta_hat.shape[1])]
        moving = np.flatnonzero(np.ptp(result.theta_hat, axis=0) > 0)
        for index in moving:
            axis.plot(result.t, result.theta_hat[:, index], lw=0.8, label=names[index])
        if 0 < moving.size <= 12:
            axis.legend(fontsize="small", ncol=2)
    axis.set_xlabel("time [s]")
    axis.grid(alpha=0.3)
    return figure


def plot(result: Result, kind: str = "tracking", **options: object) -> Figure:
    """One of the figures by name: ``"tracking"``, ``"error"``, ``"torque"``, ``"disturbance"``, ``"estimate"``."""
    views = {"tracking": tracking, "error": error, "torque": torque, "disturbance": disturbance, "estimate": estimate}
    if kind not in views:
        raise UnknownNameError("plot kind", kind, list(KINDS))
    return views[kind](result, **options)  # type: ignore[operator]


def save_figure(figure: Figure, path: str | Path, dpi: int = 120) -> Path:
    """Write a figure as PNG and return the path."""
    path = Path(path)
    atomic_write(path, lambda handle: figure.savefig(handle, format="png", dpi=dpi))
    return path
