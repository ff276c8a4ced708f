"""Offline 3D animation of a recorded run: one self-contained HTML file, made with meshcat.

:func:`animate` reads a :class:`nasmc.Result` (nothing is re-simulated), finds its robot from
``result.meta``, and writes one HTML file that any current browser opens from disk, with no
server and no network: the arm moving in real time, the desired motion as a translucent ghost
arm driven by ``result.q_des``, and the actual and desired end-effector paths as lines.

How the file is made:

- Pinocchio's :class:`pinocchio.visualize.MeshcatVisualizer` loads the geometry into a meshcat
  scene, once (``Robot.visual_model``: primitives, and the triangles of the meshes Pinocchio
  resolved from ``package://``, in the URDF's colours). The ghost is a second copy of the
  moving links, tinted and translucent, and drawn behind the arm where the two coincide.
- The run is decimated to ``fps`` frames per second and stored as a
  :class:`meshcat.animation.Animation`: per frame, only the pose (position and quaternion) of
  each moving link. Mesh data is therefore in the file once (for the arm, once more for its
  ghost), whatever the length of the run.
- meshcat keeps the scene in a local server process, which hands back the whole page through
  :meth:`meshcat.Visualizer.static_html`. nasmc starts that server itself, bound to the loopback
  interface only (meshcat 0.3.2 would listen on every interface), and kills it, waiting for it
  to exit, as soon as the page is received.
- The page is then repacked: each of meshcat's scene commands is gzip-compressed (meshes
  shrink to about half, Collada files to a quarter) and a small script replays them in order
  with the browser's ``DecompressionStream`` (Chrome/Edge 80+, Firefox 113+, Safari 16.4+;
  pass ``compress=False`` for older browsers).

Controlling time in the page: the URL fragment ``#t=SECONDS`` (e.g. ``run.html#t=2.5``) pauses
the animation at that time since the start of the run instead of playing it; changing the
fragment seeks again. When the scene is loaded (and sought), the page sets the attribute
``data-nasmc-state="ready"`` on its ``<html>`` element. Headless browsers use both to take
screenshots of given moments (see ``tests/test_animation.py``).
"""

from __future__ import annotations

import base64
import contextlib
import gzip
import json
import re
import subprocess
import sys
import tempfile
import threading
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt
import pinocchio as pin
from numpy.typing import NDArray

from ..common.output import atomic_write, check_writable
from ..common.validation import as_array
from ..errors import AnimationError, NonFiniteError, ParameterError, RobotNotFoundError, UnknownNameError
from ..model.robot import Robot

if TYPE_CHECKING:
    import meshcat

    from .result import Result

#: Frame rates :func:`animate` accepts [frames/s].
FPS_RANGE = (1.0, 120.0)
#: Colour (RGB, 0–1) and opacity of the ghost arm that follows the desired motion.
GHOST_COLOR = (0.15, 0.75, 0.35)
GHOST_OPACITY = 0.35
#: Colours (0xRRGGBB) of the actual and desired end-effector paths.
ACTUAL_PATH_COLOR = 0xD9480F
DESIRED_PATH_COLOR = 0x2F9E44
#: Spacing [m] and colour of the floor grid.
FLOOR_SPACING = 0.1
FLOOR_COLOR = 0x9AA5B1
#: Length of the x (red), y (green), z (blue) axes drawn at the base [m].
AXES_LENGTH = 0.2
#: Default viewing direction, from the robot's centre towards the camera (world frame, z up).
CAMERA_DIRECTION = (0.55, -1.6, 0.65)
#: Seconds to wait for the meshcat server to start and to answer a request.
SERVER_TIMEOUT = 60.0

# Vertical field of view of meshcat's default camera [deg].
_CAMERA_FOV_DEG = 75.0
# Root names of the scene's parts.
_ROBOT_NODE = "robot"
_GHOST_NODE = "ghost"
_PATHS_NODE = "paths"
_FLOOR_NODE = "floor"
_AXES_NODE = "base_axes"

# Runs meshcat's server with its web server bound to 127.0.0.1 (its zmq socket already is), and
# exits when its standard input closes: when nasmc closes it, or ends in any way.
_SERVER_SCRIPT = """
import os
import sys
import threading

import tornado.web
from meshcat.servers import zmqserver


def _exit_with_parent():
    sys.stdin.buffer.read()
    os._exit(0)


threading.Thread(target=_exit_with_parent, daemon=True).start()

_listen = tornado.web.Application.listen


def _listen_on_loopback(self, port, address=None, **kwargs):
    return _listen(self, port, "127.0.0.1", **kwargs)


tornado.web.Application.listen = _listen_on_loopback
zmqserver.main()
"""

# One scene command in meshcat 0.3.2's static HTML.
_COMMAND = re.compile(
    r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)\s*'
    r"\.then\(res => res\.arrayBuffer\(\)\)\s*"
    r"\.then\(buffer => viewer\.handle_command_bytearray\(new Uint8Array\(buffer\)\)\);"
)

# Replays the scene commands in order, then applies #t=SECONDS. Filled with the commands.
_LOADER = """<script>
/* nasmc: replay the scene, then seek to #t=SECONDS (paused) if the URL has it. */
(function () {
  const commands = %(commands)s;
  const compressed = %(compressed)s;
  const root = document.documentElement;
  function seekToFragment() {
    const match = /(?:^#|&)t=([-+0-9.eE]+)/.exec(window.location.hash);
    if (!match || !viewer.animator.actions.length) {
      return;
    }
    const time = Math.max(0, Math.min(viewer.animator.duration, parseFloat(match[1])));
    viewer.animator.pause();
    viewer.animator.seek(time);
    viewer.animator.display_progress(time);
  }
  async function decode(data) {
    let response = await fetch("data:application/octet-stream;base64," + data);
    if (compressed) {
      response = new Response(response.body.pipeThrough(new DecompressionStream("gzip")));
    }
    return new Uint8Array(await response.arrayBuffer());
  }
  async function load() {
    if (compressed && typeof DecompressionStream === "undefined") {
      throw new Error("this browser lacks DecompressionStream; make the file with compress=False");
    }
    for (const data of commands) {
      viewer.handle_command_bytearray(await decode(data));
    }
    seekToFragment();
    window.addEventListener("hashchange", seekToFragment);
    root.setAttribute("data-nasmc-state", "ready");
  }
  load().catch(function (error) {
    root.setAttribute("data-nasmc-state", "error");
    const note = document.createElement("p");
    note.style = "position:absolute;top:0;left:0;margin:1em;color:#a00;font:16px sans-serif";
    note.textContent = "nasmc animation: " + error.message;
    document.body.appendChild(note);
  });
})();
</script>
"""


@dataclass(frozen=True)
class _Scene:
    """What one animation shows, computed from a result before meshcat is involved.

    Attributes:
        actual: Pinocchio configurations of the arm at each frame, shape (F, nq).
        desired: Pinocchio configurations of the desired motion at each frame, shape (F, nq).
        actual_path: End-effector positions of the arm, shape (F, 3) [m].
        desired_path: End-effector positions of the desired motion, shape (F, 3) [m].
        low: Lowest corner of the box holding the whole motion, shape (3,) [m].
        high: Highest corner of that box, shape (3,) [m].
        camera: Camera position, shape (3,) [m].
    """

    actual: NDArray[np.float64]
    desired: NDArray[np.float64]
    actual_path: NDArray[np.float64]
    desired_path: NDArray[np.float64]
    low: NDArray[np.float64]
    high: NDArray[np.float64]
    camera: NDArray[np.float64]

    @property
    def center(self) -> NDArray[np.float64]:
        """Centre of the box holding the whole motion, shape (3,) [m]."""
        return 0.5 * (self.low + self.high)


def animate(
    result: Result,
    path: str | Path,
    *,
    fps: float = 30.0,
    ghost: bool = True,
    paths: bool = True,
    robot: Robot | None = None,
    end_effector: str | None = None,
    camera: npt.ArrayLike | None = None,
    grid: bool = True,
    mesh_files: bool = False,
    compress: bool = True,
    force: bool = False,
) -> Path:
    """Write a run as one self-contained HTML animation (meshcat, offline).

    Open the file in a browser: the arm plays in real time; drag to orbit, scroll to zoom, and
    use meshcat's "Animations" panel to pause, scrub or slow down. Append ``#t=SECONDS`` to the
    file's URL to open it paused at that time.

    Args:
        result: The recorded run (nothing is re-simulated).
        path: The HTML file to write (written atomically).
        fps: Frames per second of the animation [1/s], 1 to 120; the run is decimated to it
            (each frame shows the recorded row nearest its time).
        ghost: Show the desired motion (``result.q_des``) as a translucent green ghost arm.
        paths: Draw the end-effector paths: actual (orange) and desired (green).
        robot: The robot to draw; default found from ``result.meta`` (an example name, else
            its ``urdf_path``). Pass it for robots built another way (e.g. locked joints).
        end_effector: The frame whose path is drawn; default the point of the last link
            farthest from its joint (a tool frame, or the tip of the last link's geometry).
        camera: Camera position in the world frame, shape (3,) [m]; default framed on the
            box holding the whole motion, seen from the front (-y), right and above.
        grid: Draw a floor grid (lines FLOOR_SPACING apart) under the motion.
        mesh_files: Embed the mesh files themselves (Collada, STL, OBJ), with their own
            colours, instead of the triangles Pinocchio loaded from them in the URDF's colour.
            meshcat 0.3 drops parts of some Collada files (UR5's); the default draws every arm
            whole, and is smaller.
        compress: Gzip the scene inside the file (about half the size with meshes;
            needs a browser with ``DecompressionStream``, as every current one has).
        force: Overwrite an existing file.

    Returns:
        The path written.

    Raises:
        RobotNotFoundError: The result's robot cannot be found or does not match the result.
        OutputExistsError: ``path`` exists and ``force`` is false.
        ParameterError: ``fps`` out of range.
        NonFiniteError: The result holds NaN or infinite positions.
        UnknownNameError: ``end_effector`` is not a frame of the robot.
        AnimationError: meshcat's server could not be started or did not answer.
    """
    path = Path(path)
    check_writable([path], force)
    robot = robot if robot is not None else robot_for(result)
    scene = _plan(result, robot, fps=fps, end_effector=end_effector, camera=camera)
    with _meshcat_server() as (visualizer, _):
        _build(visualizer, robot, scene, fps=fps, ghost=ghost, paths=paths, grid=grid, mesh_files=mesh_files)
        html = visualizer.static_html()  # the page with the whole scene, from the server
    page = _repack(html, compress=compress)
    atomic_write(path, lambda handle: handle.write(page))
    return path


class LiveViewer:
    """A meshcat viewer of a run, served on the loopback interface until :meth:`close`.

    Made by :func:`serve`; use it as a context manager, or call :meth:`close`.

    Attributes:
        url: The viewer's address (``http://127.0.0.1:PORT/static/``).
    """

    def __init__(self, stack: contextlib.ExitStack, url: str) -> None:
        self._stack = stack
        self.url = url

    def close(self) -> None:
        """Stop the meshcat server (kills its process and waits for it)."""
        self._stack.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()


def serve(
    result: Result,
    *,
    fps: float = 30.0,
    ghost: bool = True,
    paths: bool = True,
    robot: Robot | None = None,
    end_effector: str | None = None,
    camera: npt.ArrayLike | None = None,
    grid: bool = True,
    mesh_files: bool = False,
) -> LiveViewer:
    """Show a run in a live meshcat viewer (a local server on 127.0.0.1) instead of a file.

    Args:
        result: The recorded run.
        fps: Frames per second [1/s], as for :func:`animate`.
        ghost: As for :func:`animate`.
        paths: As for :func:`animate`.
        robot: As for :func:`animate`.
        end_effector: As for :func:`animate`.
        camera: As for :func:`animate`.
        grid: As for :func:`animate`.
        mesh_files: As for :func:`animate`.

    Returns:
        The viewer: open its :attr:`~LiveViewer.url` in a browser; close it when done.

    Raises:
        RobotNotFoundError, ParameterError, NonFiniteError, UnknownNameError, AnimationError:
            As for :func:`animate`.
    """
    robot = robot if robot is not None else robot_for(result)
    scene = _plan(result, robot, fps=fps, end_effector=end_effector, camera=camera)
    stack = contextlib.ExitStack()
    try:
        visualizer, url = stack.enter_context(_meshcat_server())
        _build(visualizer, robot, scene, fps=fps, ghost=ghost, paths=paths, grid=grid, mesh_files=mesh_files)
    except BaseException:
        stack.close()
        raise
    return LiveViewer(stack, url)


def robot_for(result: Result) -> Robot:
    """The robot a result was recorded on, from its metadata.

    ``meta["robot"]`` names an example (:func:`nasmc.examples`), or else ``meta["urdf_path"]``
    is loaded with ``meta["gravity"]``. The robot's joints must match ``meta["joint_names"]``.

    Args:
        result: The run.

    Returns:
        The robot (its inertial parameters are the URDF's; only the geometry matters here).

    Raises:
        RobotNotFoundError: Neither is available, the URDF cannot be loaded, or its joints
            differ from the result's.
    """
    from ..errors import NasmcError
    from ..model.catalog import EXAMPLES, load_example

    meta = result.meta
    name = meta.get("robot")
    urdf_path = meta.get("urdf_path")
    fix = "pass the robot explicitly (animate(result, path, robot=...), or --robot on the command line)"
    try:
        if name in EXAMPLES:
            robot = load_example(str(name))
        elif urdf_path:
            if not Path(urdf_path).is_file():
                raise RobotNotFoundError(
                    f"the result's robot {name!r} was loaded from {urdf_path}, which is gone; {fix}"
                )
            robot = Robot.from_urdf(urdf_path, gravity=float(meta.get("gravity", 9.81)), name=name)
        else:
            raise RobotNotFoundError(
                f"the result names no known robot (robot={name!r}, no urdf_path in its metadata); {fix}"
            )
    except RobotNotFoundError:
        raise
    except NasmcError as error:
        raise RobotNotFoundError(f"cannot load the result's robot {name!r}: {error}; {fix}") from None
    _check_match(result, robot, fix)
    return robot


def _check_match(result: Result, robot: Robot, fix: str) -> None:
    names = result.meta.get("joint_names")
    if robot.ndof != result.ndof or (names is not None and list(names) != robot.joint_names):
        raise RobotNotFoundError(
            f"the robot {robot.name!r} has joints {robot.joint_names}, the result has {result.ndof} "
            f"({result.joint_names}); {fix}"
        )


# ---------------------------------------------------------------------------- planning
def _plan(
    result: Result,
    robot: Robot,
    *,
    fps: float,
    end_effector: str | None,
    camera: npt.ArrayLike | None,
) -> _Scene:
    """Decimate the run, compute the end-effector paths and frame the camera."""
    fps = _check_fps(fps)
    _check_match(result, robot, "pass the robot the result was recorded on")
    if result.steps < 1:
        raise ParameterError("result", f"{result.steps} steps", "the run is empty; nothing to animate")
    for name in ("q", "q_des"):
        if not np.all(np.isfinite(getattr(result, name))):
            raise NonFiniteError(f"result.{name}")
    _, rows = decimate(result.t, fps)
    actual = np.array([robot.configuration(result.q[row]) for row in rows])
    desired = np.array([robot.configuration(result.q_des[row]) for row in rows])
    joint, point = _end_effector(robot, end_effector)
    actual_path, actual_points = _trace(robot, actual, joint, point)
    desired_path, desired_points = _trace(robot, desired, joint, point)
    points = np.vstack([actual_points, desired_points])
    low, high = points.min(axis=0), points.max(axis=0)
    if camera is None:
        position = _default_camera(0.5 * (low + high), float(np.linalg.norm(high - low)) / 2)
    else:
        position = as_array("camera", camera, (3,), "a position [x, y, z] in metres")
    return _Scene(actual, desired, actual_path, desired_path, low, high, position)


def decimate(t: npt.ArrayLike, fps: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Frame times at a frame rate, and the recorded row nearest each.

    Args:
        t: Recorded times, increasing, shape (N,) [s].
        fps: Frames per second [1/s].

    Returns:
        The frame times since t[0], k / fps for every k ≥ 0 with k / fps ≤ t[-1] − t[0], shape
        (F,) [s]; and for each frame the index of the row of t nearest its time, shape (F,).
    """
    elapsed = np.asarray(t, dtype=np.float64) - np.asarray(t, dtype=np.float64)[0]
    times = np.arange(int(np.floor(elapsed[-1] * fps + 1e-9)) + 1) / fps
    right = np.clip(np.searchsorted(elapsed, times), 0, len(elapsed) - 1)
    left = np.clip(right - 1, 0, None)
    nearer_left = np.abs(elapsed[left] - times) <= np.abs(elapsed[right] - times)
    return times, np.where(nearer_left, left, right).astype(np.int64)


def _check_fps(fps: float) -> float:
    try:
        value = float(fps)
    except (TypeError, ValueError):
        raise ParameterError("fps", fps, "expected a number of frames per second") from None
    low, high = FPS_RANGE
    if not low <= value <= high:
        raise ParameterError("fps", fps, f"use {low:g} to {high:g} frames per second (30 to 60 plays smoothly)")
    return value


def _end_effector(robot: Robot, frame: str | None) -> tuple[int, NDArray[np.float64]]:
    """The joint an end-effector point moves with, and the point in that joint's frame [m]."""
    model = robot.model
    if frame is not None:
        names = [f.name for f in model.frames]
        if frame not in names:
            raise UnknownNameError("end-effector frame", frame, names)
        found = model.frames[model.getFrameId(frame)]
        return int(found.parentJoint), np.array(found.placement.translation)
    last = model.njoints - 1
    candidates = [np.zeros(3)]
    candidates += [np.array(f.placement.translation) for f in model.frames if f.parentJoint == last]
    if robot.visual_model is not None:
        candidates += [
            np.array(g.placement.translation) for g in robot.visual_model.geometryObjects if g.parentJoint == last
        ]
    return last, max(candidates, key=lambda p: float(np.linalg.norm(p)))


def _trace(
    robot: Robot, configurations: NDArray[np.float64], joint: int, point: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """End-effector positions (F, 3) and every joint origin and link geometry centre [m]."""
    model, data = robot.model, _fresh_data(robot)
    path = np.empty((len(configurations), 3))
    points = []
    geometry = robot.visual_model
    geometry_data = pin.GeometryData(geometry) if geometry is not None else None
    for k, configuration in enumerate(configurations):
        pin.forwardKinematics(model, data, configuration)
        path[k] = data.oMi[joint].act(point)
        points += [data.oMi[j].translation.copy() for j in range(model.njoints)]
        if geometry is not None:
            pin.updateGeometryPlacements(model, data, geometry, geometry_data)
            points += [placement.translation.copy() for placement in geometry_data.oMg]
    points.append(path.min(axis=0))
    points.append(path.max(axis=0))
    return path, np.array(points)


def _fresh_data(robot: Robot) -> pin.Data:
    """A new Pinocchio data for the robot's model (the robot's own is shared by its methods)."""
    return robot.model.createData()


def _default_camera(center: NDArray[np.float64], radius: float) -> NDArray[np.float64]:
    """A camera that sees a sphere of ``radius`` [m] about ``center``, from CAMERA_DIRECTION."""
    radius = max(radius, 0.05) + 0.05  # room for the links' thickness
    distance = radius / np.sin(np.deg2rad(_CAMERA_FOV_DEG) / 2)
    direction = np.asarray(CAMERA_DIRECTION) / np.linalg.norm(CAMERA_DIRECTION)
    return center + distance * direction


# ---------------------------------------------------------------------------- meshcat
@contextlib.contextmanager
def _meshcat_server() -> Iterator[tuple[meshcat.Visualizer, str]]:
    """Start meshcat's server on 127.0.0.1 and connect to it; kill it on exit.

    Yields:
        The visualizer and the server's web address.

    Raises:
        AnimationError: The server did not start, or did not answer a request, within
            SERVER_TIMEOUT.
    """
    _import_quietly()
    import meshcat
    import zmq
    from meshcat.visualizer import ViewerWindow

    with tempfile.TemporaryFile() as errors:
        process = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVER_SCRIPT],
            stdin=subprocess.PIPE,  # the server exits when this closes, even if nasmc is killed
            stdout=subprocess.PIPE,
            stderr=errors,
            start_new_session=True,
        )
        visualizer = None
        try:
            zmq_url, web_url = _server_addresses(process, errors)
            # ViewerWindow(zmq_url, start_server=False) would print the URL and open two sockets.
            window = ViewerWindow.__new__(ViewerWindow)
            window.server_proc, window.zmq_url, window.web_url = None, zmq_url, web_url
            window.connect_zmq()
            visualizer = meshcat.Visualizer(window=window)
            socket = window.zmq_socket
            socket.setsockopt(zmq.RCVTIMEO, int(1000 * SERVER_TIMEOUT))
            socket.setsockopt(zmq.SNDTIMEO, int(1000 * SERVER_TIMEOUT))
            socket.setsockopt(zmq.LINGER, 0)
            yield visualizer, web_url
        except zmq.error.Again:
            raise AnimationError(
                f"meshcat's server did not answer within {SERVER_TIMEOUT:g} s; try again (the machine may be busy)"
            ) from None
        finally:
            if visualizer is not None:
                visualizer.window.zmq_socket.close(linger=0)
            process.kill()
            process.wait()
            for pipe in (process.stdin, process.stdout):
                if pipe is not None:
                    pipe.close()


def _import_quietly() -> None:
    """Import meshcat and Pinocchio's viewer without their deprecation notes (pyzmq's ioloop)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat.animation
        import meshcat.geometry
        import meshcat.visualizer  # noqa: F401
        import pinocchio.visualize  # noqa: F401


def _server_addresses(process: subprocess.Popen, errors: Any) -> tuple[str, str]:
    """Read the zmq and web addresses meshcat's server prints when it is ready."""
    lines: list[str] = []

    def read() -> None:
        assert process.stdout is not None
        for raw in process.stdout:
            line = raw.decode("utf-8", "replace").strip()
            lines.append(line)
            if line.startswith("web_url="):
                return

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(SERVER_TIMEOUT)
    found = dict(line.split("=", 1) for line in lines if "=" in line)
    if "zmq_url" not in found or "web_url" not in found:
        exited = process.poll()
        process.kill()
        process.wait()
        errors.seek(0)
        last = errors.read().decode("utf-8", "replace").strip().splitlines()[-1:] or ["no message"]
        what = f"exited with status {exited}" if exited is not None else f"did not start within {SERVER_TIMEOUT:g} s"
        raise AnimationError(
            f"meshcat's server {what} ({last[0]}); check that meshcat is installed "
            "(`pip install meshcat`) and that ports from 6000 and 7000 up on 127.0.0.1 are free"
        )
    return found["zmq_url"], found["web_url"]


def _build(
    visualizer: meshcat.Visualizer,
    robot: Robot,
    scene: _Scene,
    *,
    fps: float,
    ghost: bool,
    paths: bool,
    grid: bool,
    mesh_files: bool,
) -> None:
    """Send the geometry, the paths, the camera and the animation to meshcat."""
    import meshcat.geometry as mg
    import meshcat.transformations as tf
    from meshcat.animation import Animation

    arms = []
    if robot.visual_model is not None:
        shown = robot.visual_model if mesh_files else _triangles(robot.visual_model, moving_only=False)
        arms.append((_ROBOT_NODE, shown, None, scene.actual))
        if ghost:
            ghost_geometry = _triangles(robot.visual_model, moving_only=True)
            arms.append((_GHOST_NODE, ghost_geometry, [*GHOST_COLOR, GHOST_OPACITY], scene.desired))
    animation = Animation(default_framerate=fps)
    for root, geometry, color, configurations in arms:
        if geometry is None:
            continue
        nodes = _load_arm(visualizer, robot, geometry, root, color, configurations[0])
        _add_tracks(animation, visualizer, robot, geometry, nodes, configurations)
    if paths:
        for name, points, color in (
            ("actual", scene.actual_path, ACTUAL_PATH_COLOR),
            ("desired", scene.desired_path, DESIRED_PATH_COLOR),
        ):
            line = mg.Line(mg.PointsGeometry(points.T.astype(np.float32)), mg.LineBasicMaterial(color=color))
            visualizer[f"{_PATHS_NODE}/{name}"].set_object(line)
    # meshcat 0.3's camera always looks at (and orbits about) the origin of the page: move the
    # whole scene so that the centre of the motion is there, and put the camera relative to it.
    visualizer.set_transform(tf.translation_matrix(-scene.center))
    offset = scene.camera - scene.center
    # The camera node is y-up: an offset (x, y, z) of the z-up world is (x, z, -y) there.
    visualizer["/Cameras/default/rotated/<object>"].set_property("position", [offset[0], offset[2], -offset[1]])
    # meshcat's own grid (20 m, lines 0.5 m apart) and axes sit at the page's origin: replace them.
    visualizer["/Grid"].set_property("visible", False)
    visualizer["/Axes"].set_property("visible", False)
    visualizer[_AXES_NODE].set_object(mg.triad(AXES_LENGTH))
    if grid:
        visualizer[_FLOOR_NODE].set_object(_floor(scene.low, scene.high))
    visualizer.set_animation(animation, play=True, repetitions=_REPEAT_FOREVER)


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


def _add_tracks(
    animation: Any,
    visualizer: meshcat.Visualizer,
    robot: Robot,
    geometry: pin.GeometryModel,
    nodes: list[str],
    configurations: NDArray[np.float64],
) -> None:
    """One pose per frame for every geometry that moves (poses only: no mesh data)."""
    model, data = robot.model, _fresh_data(robot)
    geometry_data = pin.GeometryData(geometry)
    moving = [i for i, g in enumerate(geometry.geometryObjects) if g.parentJoint != 0]
    scales = [np.diag([*geometry.geometryObjects[i].meshScale, 1.0]) for i in moving]
    for frame, configuration in enumerate(configurations):
        pin.forwardKinematics(model, data, configuration)
        pin.updateGeometryPlacements(model, data, geometry, geometry_data)
        with animation.at_frame(visualizer, frame) as frame_view:
            for index, scale in zip(moving, scales, strict=True):
                frame_view[nodes[index]].set_transform(geometry_data.oMg[index].homogeneous @ scale)


# ---------------------------------------------------------------------------- page
def _repack(html: str, *, compress: bool) -> bytes:
    """The page from meshcat, its scene commands replayed in order by nasmc's loader."""
    commands = _COMMAND.findall(html)
    if not commands:
        raise AnimationError(
            "meshcat's static page has an unexpected layout (no scene commands found); "
            "nasmc's animation is made for meshcat 0.3.x: `pip install 'meshcat>=0.3.2,<0.4'`"
        )
    stripped = _COMMAND.sub("", html)
    if compress:
        commands = [
            base64.b64encode(gzip.compress(base64.b64decode(data), compresslevel=9, mtime=0)).decode("ascii")
            for data in commands
        ]
    loader = _LOADER % {"commands": json.dumps(commands), "compressed": "true" if compress else "false"}
    head, tail = stripped.rsplit("</body>", 1)
    return (head + loader + "</body>" + tail).encode("utf-8")


def scene_commands(page: str | bytes) -> list[dict[str, Any]]:
    """The meshcat commands stored in a page written by :func:`animate`, decoded (for tests).

    Args:
        page: The HTML file's content.

    Returns:
        The commands in replay order, as meshcat's msgpack dictionaries.
    """
    import umsgpack

    text = page.decode("utf-8") if isinstance(page, bytes) else page
    match = re.search(r"const commands = (\[.*?\]);\s*const compressed = (true|false);", text, re.DOTALL)
    if match is None:
        raise AnimationError("not a page written by nasmc.animation.animate (no scene commands)")
    compressed = match.group(2) == "true"
    commands = []
    for data in json.loads(match.group(1)):
        raw = base64.b64decode(data)
        commands.append(umsgpack.unpackb(gzip.decompress(raw) if compressed else raw))
    return commands
