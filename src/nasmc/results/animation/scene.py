"""The meshcat scene of an animation: the arm, its ghost, the end-effector paths, floor and camera.

Pinocchio's :class:`pinocchio.visualize.MeshcatVisualizer` loads the geometry, once
(``Robot.visual_model``: primitives, and the triangles of the meshes Pinocchio resolved from
``package://``, in the URDF's colours). The ghost is a second copy of the moving links, tinted
and translucent, and drawn behind the arm where the two coincide. The desired end-effector path
is a translucent green tube and the actual path a thin orange line drawn over it, so that two
paths a centimetre apart read as a line beside (or inside) a band, not as interleaved pixels.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from ...model.robot import Robot
from .plan import Scene
from .tracks import add_tracks

if TYPE_CHECKING:
    import meshcat

#: Colour (RGB, 0–1) and opacity of the ghost arm that follows the desired motion.
GHOST_COLOR = (0.15, 0.75, 0.35)
GHOST_OPACITY = 0.35
#: Colours (0xRRGGBB) of the actual and desired end-effector paths.
ACTUAL_PATH_COLOR = 0xD9480F
DESIRED_PATH_COLOR = 0x2F9E44
#: Opacity of the desired path's tube, and its radius as a fraction of the motion's size
#: (the diagonal of the box holding it), clipped to PATH_RADIUS_RANGE [m].
DESIRED_PATH_OPACITY = 0.45
PATH_RADIUS_FRACTION = 0.004
PATH_RADIUS_RANGE = (0.002, 0.015)
#: Spacing [m] and colour of the floor grid.
FLOOR_SPACING = 0.1
FLOOR_COLOR = 0x9AA5B1
#: Length of the x (red), y (green), z (blue) axes drawn at the base [m].
AXES_LENGTH = 0.2

# Root names of the scene's parts.
ROBOT_NODE = "robot"
GHOST_NODE = "ghost"
PATHS_NODE = "paths"
FLOOR_NODE = "floor"
AXES_NODE = "base_axes"
# Sides of the desired path's tube.
_TUBE_SIDES = 8


def build(
    visualizer: meshcat.Visualizer,
    robot: Robot,
    scene: Scene,
    *,
    fps: float,
    ghost: bool,
    paths: bool,
    grid: bool,
    mesh_files: bool,
    progress: Callable[[float], None] | None = None,
) -> None:
    """Send the geometry, the paths, the camera and the animation to meshcat.

    Args:
        visualizer: The visualizer connected to nasmc's meshcat server.
        robot: The robot to draw.
        scene: What the animation shows (:func:`nasmc.results.animation.plan.plan`).
        fps: Frames per second [1/s].
        ghost: Draw the desired motion as a translucent ghost arm.
        paths: Draw the end-effector paths.
        grid: Draw the floor grid.
        mesh_files: Embed the mesh files instead of the triangles Pinocchio loaded.
        progress: Called with the fraction of the animation's tracks done.
    """
    import meshcat.geometry as mg
    from meshcat.animation import Animation

    arms = []
    if robot.visual_model is not None:
        shown = robot.visual_model if mesh_files else _triangles(robot.visual_model, moving_only=False)
        arms.append((ROBOT_NODE, shown, None, scene.actual))
        if ghost:
            ghost_geometry = _triangles(robot.visual_model, moving_only=True)
            arms.append((GHOST_NODE, ghost_geometry, [*GHOST_COLOR, GHOST_OPACITY], scene.desired))
    animation = Animation(default_framerate=fps)
    for number, (root, geometry, color, configurations) in enumerate(arms):
        nodes = _load_arm(visualizer, robot, geometry, root, color, configurations[0])
        share = None if progress is None else _share(progress, number, len(arms))
        add_tracks(animation, visualizer, robot, geometry, nodes, configurations, share)
    if paths:
        _draw_paths(visualizer, scene)
    _frame_camera(visualizer, scene)
    visualizer[AXES_NODE].set_object(mg.triad(AXES_LENGTH))
    if grid:
        visualizer[FLOOR_NODE].set_object(_floor(scene.low, scene.high))
    visualizer.set_animation(animation, play=True, repetitions=_REPEAT_FOREVER)


def _share(progress: Callable[[float], None], number: int, count: int) -> Callable[[float], None]:
    """The progress of part ``number`` of ``count`` equal parts, as a fraction of the whole."""
    return lambda fraction: progress((number + fraction) / count)


def _frame_camera(visualizer: meshcat.Visualizer, scene: Scene) -> None:
    """Centre the motion on the page's origin, place the camera, hide meshcat's own grid and axes."""
    import meshcat.transformations as tf

    # meshcat 0.3's camera always looks at (and orbits about) the origin of the page: move the
    # whole scene so that the centre of the motion is there, and put the camera relative to it.
    visualizer.set_transform(tf.translation_matrix(-scene.center))
    offset = scene.camera - scene.center
    # The camera node is y-up: an offset (x, y, z) of the z-up world is (x, z, -y) there.
    visualizer["/Cameras/default/rotated/<object>"].set_property("position", [offset[0], offset[2], -offset[1]])
    # meshcat's own grid (20 m, lines 0.5 m apart) and axes sit at the page's origin: replace them.
    visualizer["/Grid"].set_property("visible", False)
    visualizer["/Axes"].set_property("visible", False)


def path_radius(scene: Scene) -> float:
    """Radius of the desired path's tube [m]: PATH_RADIUS_FRACTION of the motion's size, clipped."""
    low, high = PATH_RADIUS_RANGE
    return float(np.clip(PATH_RADIUS_FRACTION * scene.size, low, high))


def _draw_paths(visualizer: meshcat.Visualizer, scene: Scene) -> None:
    """The desired path as a translucent green tube, the actual path as an orange line drawn over it."""
    import meshcat.geometry as mg

    tube = tube_mesh(scene.desired_path, path_radius(scene))
    if tube is not None:
        material = mg.MeshBasicMaterial(
            color=DESIRED_PATH_COLOR, transparent=True, opacity=DESIRED_PATH_OPACITY, depthWrite=False
        )
        visualizer[f"{PATHS_NODE}/desired"].set_object(mg.Mesh(mg.TriangularMeshGeometry(*tube), material))
    # Transparent and drawn last (renderOrder 1), the line is painted over the tube, never under it.
    line = mg.Line(
        mg.PointsGeometry(scene.actual_path.T.astype(np.float32)),
        mg.LineBasicMaterial(color=ACTUAL_PATH_COLOR, transparent=True, opacity=1.0),
    )
    visualizer[f"{PATHS_NODE}/actual"].set_object(_drawn_last(line))


def _drawn_last(scene_object: Any) -> Any:
    """The meshcat object with ``renderOrder`` 1, so three.js draws it after the translucent tube."""
    lower = scene_object.lower

    def lower_drawn_last() -> dict[str, Any]:
        data = lower()
        data["object"]["renderOrder"] = 1
        return data

    scene_object.lower = lower_drawn_last
    return scene_object


def tube_mesh(
    points: NDArray[np.float64], radius: float, sides: int = _TUBE_SIDES
) -> tuple[NDArray[np.float32], NDArray[np.uint32]] | None:
    """A tube of ``radius`` [m] along a polyline: its vertices (F·sides, 3) and triangles (M, 3).

    Consecutive points closer than 1 µm are merged; each ring is perpendicular to the path, its
    orientation carried along by projection (no twist). None when fewer than two points remain.

    Args:
        points: The path, shape (F, 3) [m].
        radius: The tube's radius [m].
        sides: Vertices per ring.
    """
    points = np.asarray(points, dtype=np.float64)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > 1e-6])
    points = points[keep]
    count = len(points)
    if count < 2:
        return None
    tangents = np.gradient(points, axis=0)
    tangents /= np.linalg.norm(tangents, axis=1, keepdims=True)
    normals = np.empty_like(points)
    normal = np.cross(tangents[0], [0.0, 0.0, 1.0] if abs(tangents[0][2]) < 0.9 else [1.0, 0.0, 0.0])
    for k, tangent in enumerate(tangents):
        normal = normal - (normal @ tangent) * tangent
        if np.linalg.norm(normal) < 1e-9:
            normal = np.cross(tangent, [1.0, 0.0, 0.0] if abs(tangent[0]) < 0.9 else [0.0, 1.0, 0.0])
        normal /= np.linalg.norm(normal)
        normals[k] = normal
    binormals = np.cross(tangents, normals)
    angles = 2 * np.pi * np.arange(sides) / sides
    rings = points[:, None, :] + radius * (
        np.cos(angles)[None, :, None] * normals[:, None, :] + np.sin(angles)[None, :, None] * binormals[:, None, :]
    )
    k, j = np.meshgrid(np.arange(count - 1), np.arange(sides), indexing="ij")
    a, b = k * sides + j, k * sides + (j + 1) % sides
    c, d = a + sides, b + sides
    faces = np.concatenate([np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)])
    return rings.reshape(-1, 3).astype(np.float32), faces.astype(np.uint32)


def _floor(low: NDArray[np.float64], high: NDArray[np.float64]) -> Any:
    """A square grid of lines FLOOR_SPACING apart under the motion's box (low, high) [m] and the base.

    It lies at z = 0, or just below the motion if the arm reaches lower; its lines fall on
    multiples of FLOOR_SPACING, so that two of them cross at the base.
    """
    import meshcat.geometry as mg

    floor_low, floor_high = np.minimum(low[:2], 0.0), np.maximum(high[:2], 0.0)  # (x, y), the base included
    half = 0.5 * float(np.max(floor_high - floor_low)) + 2 * FLOOR_SPACING
    middle = 0.5 * (floor_low + floor_high)
    start = FLOOR_SPACING * np.floor((middle - half) / FLOOR_SPACING)
    stop = FLOOR_SPACING * np.ceil((middle + half) / FLOOR_SPACING)
    height = min(0.0, float(low[2]) - 0.05)
    ends = []
    for x in np.arange(start[0], stop[0] + FLOOR_SPACING / 2, FLOOR_SPACING):
        ends += [[x, start[1], height], [x, stop[1], height]]
    for y in np.arange(start[1], stop[1] + FLOOR_SPACING / 2, FLOOR_SPACING):
        ends += [[start[0], y, height], [stop[0], y, height]]
    points = mg.PointsGeometry(np.array(ends, dtype=np.float32).T)
    return mg.LineSegments(points, mg.LineBasicMaterial(color=FLOOR_COLOR, transparent=True, opacity=0.5))


# three.js plays a clip this many times; msgpack carries it as a float to JavaScript's Infinity.
_REPEAT_FOREVER = float("inf")


def _triangles(visual_model: pin.GeometryModel, *, moving_only: bool) -> pin.GeometryModel:
    """A copy of the geometry whose meshes are the triangles Pinocchio loaded, not their files.

    meshcat draws those as plain triangle meshes in the geometry's colour (which the ghost
    tints), compactly (binary arrays), and whole: meshcat 0.3's Collada loader drops the parts
    of a file that has several meshes, one of them with several materials (UR5's shoulder and
    wrists). With ``moving_only``, parts fixed to the base (the same for the arm and its ghost)
    are left out.
    """
    ghost = pin.GeometryModel()
    for source in visual_model.geometryObjects:
        if moving_only and source.parentJoint == 0:
            continue
        copy = source.copy()
        if _is_mesh(copy):
            copy.meshPath = ""  # draw the loaded triangles (already scaled) instead of the file
            copy.meshScale = np.ones(3)
        ghost.addGeometryObject(copy)
    return ghost


def _is_mesh(geometry_object: pin.GeometryObject) -> bool:
    """Whether Pinocchio holds the object's triangles (a mesh loaded through coal)."""
    try:
        import coal
    except ImportError:
        return False
    return isinstance(geometry_object.geometry, coal.BVHModelBase)


def _load_arm(
    visualizer: meshcat.Visualizer,
    robot: Robot,
    geometry: pin.GeometryModel,
    root: str,
    color: Sequence[float] | None,
    configuration: NDArray[np.float64],
) -> list[str]:
    """Load one copy of the geometry with Pinocchio's MeshcatVisualizer; its node names."""
    from pinocchio.visualize import MeshcatVisualizer

    viewer = MeshcatVisualizer(robot.model, None, geometry)
    with warnings.catch_warnings(), _drawn_behind(color is not None):
        warnings.simplefilter("ignore", UserWarning)  # "no get_image" and similar viewer notes
        viewer.initViewer(viewer=visualizer)
        viewer.loadViewerModel(rootNodeName=root, visual_color=None if color is None else list(color))
    viewer.display(configuration)
    return [viewer.getViewerNodeName(g, pin.GeometryType.VISUAL) for g in geometry.geometryObjects]


@contextlib.contextmanager
def _drawn_behind(active: bool) -> Iterator[None]:
    """While active, the materials Pinocchio makes are drawn behind surfaces they coincide with.

    Pinocchio builds each material as ``meshcat.geometry.MeshPhongMaterial()``; for the ghost,
    that class is swapped for one with a polygon offset (and no depth writes, as for any
    translucent surface). Where the arm is on its desired pose, the arm is then drawn, instead
    of a flickering mix of the two coincident surfaces.
    """
    import meshcat.geometry as mg

    original = mg.MeshPhongMaterial
    if not active:
        yield
        return

    class BehindMaterial(original):  # type: ignore[misc, valid-type]
        def __init__(self, **options: Any) -> None:
            options = {"polygonOffset": True, "polygonOffsetFactor": 2.0, "polygonOffsetUnits": 8.0, **options}
            super().__init__(depthWrite=False, **options)

    mg.MeshPhongMaterial = BehindMaterial
    try:
        yield
    finally:
        mg.MeshPhongMaterial = original
