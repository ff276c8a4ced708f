"""Reading URDF files: readable errors before Pinocchio sees the file, then Pinocchio's parser.

Pinocchio's URDF parser reports many problems tersely, or not at all. The checks here find the
common mistakes first and name the file, the line and the fix.
"""

from __future__ import annotations

import importlib.metadata
import math
import warnings
import xml.etree.ElementTree as ET
import xml.parsers.expat
from collections.abc import Iterable
from pathlib import Path

import pinocchio as pin

from .errors import ModelError, URDFError

#: Joint types of the URDF specification.
URDF_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


class MissingMeshWarning(UserWarning):
    """A mesh of the URDF's visual geometry could not be found; the robot has no visuals."""


def example_robot_data_share() -> Path | None:
    """The ``share`` folder that holds example-robot-data's ``example-robot-data/robots``.

    example-robot-data (since 4.4) ships no Python loader; its files are found through
    ``importlib.metadata``. Its URDFs use ``package://example-robot-data/robots/...``, so this
    folder is the one to pass to Pinocchio as a package directory.

    Returns:
        The folder, or None when example-robot-data is not installed.
    """
    try:
        distribution = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    for file in distribution.files or ():
        parts = Path(str(file)).parts
        if "example-robot-data" in parts:
            index = parts.index("example-robot-data")
            if index + 1 < len(parts) and parts[index + 1] == "robots" and index >= 1:
                share = Path(str(distribution.locate_file(Path(*parts[:index]))))
                if (share / "example-robot-data" / "robots").is_dir():
                    return share
    return None


def load_urdf_model(
    path: str | Path, package_dirs: Iterable[str | Path] = ()
) -> tuple[pin.Model, pin.GeometryModel | None, tuple[str, ...]]:
    """Check a URDF, then load its kinematic tree and visual geometry with Pinocchio.

    Args:
        path: The URDF file.
        package_dirs: Extra folders for ``package://`` URIs.

    Returns:
        The model, the visual geometry (None with a :class:`MissingMeshWarning` when a mesh is
        missing), and the package folders used.

    Raises:
        URDFError: The file is missing, unreadable, malformed or inconsistent.
        ModelError: The file describes a floating or planar joint.
    """
    path = Path(path)
    if not path.is_file():
        raise URDFError(path, "no such file", fix="check the path (an example robot is loaded with Robot.example)")
    check_urdf(path)
    try:
        model = pin.buildModelFromUrdf(str(path))
    except Exception as error:  # Pinocchio raises plain ValueError/RuntimeError
        raise URDFError(path, f"Pinocchio cannot read it ({_first_line(error)})") from None
    dirs = [str(Path(d)) for d in package_dirs]
    dirs += [str(parent) for parent in path.resolve().parents][:4]
    share = example_robot_data_share()
    if share is not None:
        dirs.append(str(share))
    visual_model: pin.GeometryModel | None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            visual_model = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.VISUAL, package_dirs=dirs)
    except Exception as error:
        warnings.warn(
            f"{path}: visual geometry not loaded ({_first_line(error)}); the robot has no visuals. "
            "Pass package_dirs= to resolve package:// meshes",
            MissingMeshWarning,
            stacklevel=3,
        )
        visual_model = None
    return model, visual_model, tuple(dirs)


def check_urdf(path: Path) -> None:
    """Find the usual mistakes of a URDF and explain them.

    Checks that the file is XML with a ``<robot>`` root, that links and joints have names,
    that joint types are known, that parents and children exist and form a tree, and that masses
    and inertias are finite numbers with a non-negative mass.

    Args:
        path: The URDF file.

    Raises:
        URDFError: What is wrong, with the line where the parser knows it.
        ModelError: A floating or planar joint.
    """
    root = _parse(path)
    if root.tag != "robot":
        raise URDFError(path, f"the root element is <{root.tag}>, expected <robot>", line=_line(root))
    links: set[str] = set()
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise URDFError(path, "a <link> has no name attribute", line=_line(link))
        if name in links:
            raise URDFError(path, f"link {name!r} is defined twice", line=_line(link))
        links.add(name)
        _check_inertial(path, link)
    if not links:
        raise URDFError(path, "no <link> element", fix="a URDF describes at least one link")
    parent_of: dict[str, str] = {}
    joint_names: set[str] = set()
    for joint in root.findall("joint"):
        name = joint.get("name")
        line = _line(joint)
        if not name:
            raise URDFError(path, "a <joint> has no name attribute", line=line)
        if name in joint_names:
            raise URDFError(path, f"joint {name!r} is defined twice", line=line)
        joint_names.add(name)
        kind = joint.get("type")
        if kind not in URDF_JOINT_TYPES:
            raise URDFError(
                path,
                f"joint {name!r} has type {kind!r}",
                line=line,
                fix=f"use one of {', '.join(URDF_JOINT_TYPES)}",
            )
        if kind in ("floating", "planar"):
            raise ModelError(
                f"{path}: joint {name!r} is {kind}; nasmc controls fixed-base arms with revolute, "
                "continuous and prismatic joints"
            )
        ends = {}
        for end in ("parent", "child"):
            element = joint.find(end)
            link = element.get("link") if element is not None else None
            if not link:
                raise URDFError(path, f"joint {name!r} has no <{end} link=...>", line=line)
            if link not in links:
                raise URDFError(path, f"joint {name!r} names {end} link {link!r}, which is not defined", line=line)
            ends[end] = link
        if ends["child"] in parent_of:
            raise URDFError(
                path,
                f"link {ends['child']!r} is the child of two joints; a URDF must be a tree (no loops)",
                line=line,
            )
        parent_of[ends["child"]] = ends["parent"]
        for tag, attributes, count in (
            ("axis", ("xyz",), 3),
            ("origin", ("xyz", "rpy"), 3),
            ("limit", ("lower", "upper", "effort", "velocity"), 1),
        ):
            element = joint.find(tag)
            if element is not None:
                for attribute in attributes:
                    _numbers(path, element, attribute, count=count)
    roots = links - set(parent_of)
    if len(roots) != 1:
        if not roots:
            raise URDFError(path, "the joints form a loop: every link has a parent", fix="a URDF must be a tree")
        raise URDFError(
            path,
            f"{len(roots)} links have no parent ({', '.join(sorted(roots))}); a URDF must be one connected tree",
        )
    for child in parent_of:  # a loop not through the root
        seen = {child}
        link = child
        while link in parent_of:
            link = parent_of[link]
            if link in seen:
                raise URDFError(path, f"the joints form a loop through link {link!r}", fix="a URDF must be a tree")
            seen.add(link)


def _check_inertial(path: Path, link: ET.Element) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        return
    name = link.get("name")
    mass = inertial.find("mass")
    if mass is not None:
        (value,) = _numbers(path, mass, "value", count=1, required=True)
        if value < 0:
            raise URDFError(path, f"link {name!r} has a negative mass {value}", line=_line(mass), fix="use a mass >= 0")
    inertia = inertial.find("inertia")
    if inertia is not None:
        for attribute in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            _numbers(path, inertia, attribute, count=1)
    origin = inertial.find("origin")
    if origin is not None:
        _numbers(path, origin, "xyz")
        _numbers(path, origin, "rpy")


def _numbers(path: Path, element: ET.Element, attribute: str, count: int = 3, required: bool = False) -> list[float]:
    text = element.get(attribute)
    if text is None:
        if required:
            raise URDFError(path, f"<{element.tag}> has no {attribute} attribute", line=_line(element))
        return []
    try:
        values = [float(token) for token in text.split()]
    except ValueError:
        raise URDFError(
            path, f"<{element.tag} {attribute}={text!r}> is not a list of numbers", line=_line(element)
        ) from None
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise URDFError(
            path, f"<{element.tag} {attribute}={text!r}> must hold {count} finite number(s)", line=_line(element)
        )
    return values


# Line of each parsed element, for messages (elements hash by identity).
_LINES: dict[ET.Element, int] = {}


def _parse(path: Path) -> ET.Element:
    """Parse XML with expat, remembering the line where each element starts."""
    builder = ET.TreeBuilder()
    parser = xml.parsers.expat.ParserCreate()
    lines: dict[ET.Element, int] = {}

    def start(tag: str, attributes: dict[str, str]) -> None:
        lines[builder.start(tag, attributes)] = parser.CurrentLineNumber

    parser.StartElementHandler = start
    parser.EndElementHandler = builder.end
    parser.CharacterDataHandler = builder.data
    try:
        parser.Parse(path.read_bytes(), True)
    except xml.parsers.expat.ExpatError as error:
        problem = f"not valid XML ({xml.parsers.expat.ErrorString(error.code)})"
        raise URDFError(path, problem, line=error.lineno) from None
    except OSError as error:
        raise URDFError(path, f"cannot be read ({error.strerror})") from None
    _LINES.clear()
    _LINES.update(lines)
    return builder.close()


def _line(element: ET.Element) -> int | None:
    return _LINES.get(element)


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return text[0] if text else type(error).__name__


__all__ = ["MissingMeshWarning", "check_urdf", "example_robot_data_share", "load_urdf_model"]
