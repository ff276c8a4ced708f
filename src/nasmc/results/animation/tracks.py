"""The animation's tracks: one pose per frame for every link that moves, and nothing else.

Per frame only the pose (position and quaternion) of each moving link is stored, as a
:class:`meshcat.animation.Animation`; mesh data is in the file once (for the arm, once more for
its ghost), whatever the length of the run.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ...model.robot import Robot
from .plan import fresh_data

if TYPE_CHECKING:
    import meshcat


def add_tracks(
    animation: Any,
    visualizer: meshcat.Visualizer,
    robot: Robot,
    geometry: pin.GeometryModel,
    nodes: list[str],
    configurations: NDArray[np.float64],
    progress: Callable[[float], None] | None = None,
) -> None:
    """One pose per frame for every geometry that moves (poses only: no mesh data).

    Args:
        animation: The meshcat animation the keyframes go into.
        visualizer: The visualizer holding the scene.
        robot: The robot whose kinematics place the geometry.
        geometry: The geometry loaded at ``nodes``.
        nodes: The scene path of each geometry object.
        configurations: Pinocchio configurations, one per frame, shape (F, nq).
        progress: Called with the fraction of the frames done, about every 5 %.
    """
    model, data = robot.model, fresh_data(robot)
    geometry_data = pin.GeometryData(geometry)
    moving = [i for i, g in enumerate(geometry.geometryObjects) if g.parentJoint != 0]
    scales = [np.diag([*geometry.geometryObjects[i].meshScale, 1.0]) for i in moving]
    every = max(1, len(configurations) // 20)
    for frame, configuration in enumerate(configurations):
        pin.forwardKinematics(model, data, configuration)
        pin.updateGeometryPlacements(model, data, geometry, geometry_data)
        with animation.at_frame(visualizer, frame) as frame_view:
            for index, scale in zip(moving, scales, strict=True):
                frame_view[nodes[index]].set_transform(geometry_data.oMg[index].homogeneous @ scale)
        if progress is not None and frame % every == 0:
            progress(frame / len(configurations))
