"""Reading URDF files: readable errors before Pinocchio sees the file, then Pinocchio's parser.

Pinocchio's URDF parser (urdfdom) reports many problems tersely, and some not at all: an
``<inertial>`` or ``<visual>`` it cannot read is dropped with one line on standard error, and
the model loads without that mass. :func:`check_urdf` reads what the parser reads, finds the
usual mistakes first and names the file, the line, the element and the fix.
:func:`load_urdf_model` then runs the parser with its log captured, so that whatever the checks
miss is still refused with the parser's own words, and :func:`check_model` refuses a model
without a degree of freedom or whose mass matrix is singular.
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import math
import os
import re
import stat
import sys
import tempfile
import threading
import warnings
import xml.etree.ElementTree as ET
import xml.parsers.expat
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import ModelError, NasmcWarning, URDFError
from .size import check_model_size

#: Joint types of the URDF specification.
URDF_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")

#: Geometry shapes that Pinocchio's URDF parser reads (it drops a visual with any other shape).
GEOMETRY_SHAPES = ("box", "cylinder", "sphere", "mesh")

#: Relative tolerance of the inertia-tensor checks: a principal moment may be negative, or the
#: largest exceed the sum of the other two, by this fraction of the largest (rounding in files).
INERTIA_TOLERANCE = 1e-6

#: Absolute tolerance of the inertia-tensor checks [kg·m²], for tensors that are zero up to noise.
INERTIA_FLOOR = 1e-12

#: A mass matrix whose smallest eigenvalue is at most this fraction of its largest is singular.
SINGULAR_TOLERANCE = 1e-12

# A number as urdfdom reads it (C++ stream extraction): ASCII digits, optional sign and exponent.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NUMBER_FIX = "write a decimal number such as 0.5, -2 or 1e-3 (no units, commas or underscores)"
# Whitespace that C++ stream extraction skips before a number.
_LEADING_SPACE = " \t\n\r\v\f"
# Version attribute values urdfdom accepts.
_VERSION = re.compile(r"\s*0*1\.[0-9]+")


class InertiaWarning(NasmcWarning):
    """A link inertia no rigid body has (triangle inequality broken, zero mass with inertia); dynamics compute."""


class MissingMeshWarning(NasmcWarning):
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
        URDFError: The file is missing, unreadable, malformed or inconsistent, or Pinocchio's
            parser could not read part of it. (The mass matrix is checked by the caller, after
            locking joints, with :func:`check_model`.)
        ModelError: The file describes a floating or planar joint.
    """
    path = urdf_file(path)
    check_urdf(path)
    with _captured_stderr() as log:
        try:
            model = pin.buildModelFromUrdf(str(path))
        except Exception as error:  # Pinocchio raises plain ValueError/RuntimeError
            failure: BaseException | None = error
        else:
            failure = None
    logged = _parser_errors(log.text)
    if failure is None:
        check_model_size(model.nv, path)  # before anything else allocates per-joint data
    if failure is not None:
        detail = "; ".join([*logged[:2], _first_line(failure)])
        raise URDFError(path, f"Pinocchio cannot read it ({detail})", fix="correct the element the parser names")
    if logged:  # the parser skipped an element it could not read and went on without it
        raise URDFError(
            path,
            f"Pinocchio's URDF parser skipped part of the file ({'; '.join(logged[:2])})",
            fix="correct the element the parser names",
        )
    dirs = [str(Path(d)) for d in package_dirs]
    dirs += [str(parent) for parent in path.resolve().parents][:4]
    share = example_robot_data_share()
    if share is not None:
        dirs.append(str(share))
    visual_model: pin.GeometryModel | None
    try:
        with warnings.catch_warnings(), _captured_stderr():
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


def urdf_file(path: object) -> Path:
    """The path of an existing regular file, or a URDFError that says what is there instead.

    Raises:
        URDFError: Not a path (None, bytes, a number), no such file, a folder, a device or a pipe.
    """
    if isinstance(path, bytes) or not isinstance(path, str | os.PathLike) or not str(path).strip():
        raise URDFError(repr(path), "not a path to a URDF file", fix="pass the file's path as a str or pathlib.Path")
    path = Path(path)
    try:
        mode = path.stat().st_mode
    except OSError:
        fix = "check the path (an example robot is loaded with Robot.example)"
        raise URDFError(path, "no such file", fix=fix) from None
    if stat.S_ISDIR(mode):
        raise URDFError(path, "is a folder, not a URDF file", fix="give the path of the .urdf file inside it")
    if not stat.S_ISREG(mode):
        what = "a named pipe (FIFO)" if stat.S_ISFIFO(mode) else "a device" if stat.S_ISCHR(mode) else "a special file"
        raise URDFError(path, f"is {what}, not a URDF file", fix="give the path of a .urdf file")
    return path


def check_model(model: pin.Model, path: str | Path) -> None:
    """Refuse a model without a degree of freedom, or whose mass matrix at q = 0 is singular.

    A joint whose moving links have no mass, or whose mass lies on the joint's axis, has a zero
    row in M; Pinocchio's forward dynamics then divides by zero. M is checked at q = 0 only: a
    singularity that only some other configuration has (two joint axes that line up there, with
    nothing between them) is not found.

    Args:
        model: The Pinocchio model loaded from ``path``, after locking joints (a massless joint
            may be locked to make the rest usable).
        path: The URDF file, for the message.

    Raises:
        ModelError: No degree of freedom: every joint is fixed or locked.
        URDFError: M(0) has a non-finite entry or is singular; the message names the joints.
    """
    if model.nv == 0:
        raise ModelError(
            f"{path}: no degree of freedom: every joint is fixed (or locked); make a joint revolute, continuous "
            "or prismatic, or lock fewer joints"
        )
    check_model_size(model.nv, path)  # before Pinocchio allocates its data
    upper = pin.crba(model, model.createData(), pin.neutral(model))
    mass = np.triu(upper) + np.triu(upper, 1).T
    names = [""] * model.nv
    for j in range(1, model.njoints):
        for k in range(model.joints[j].idx_v, model.joints[j].idx_v + model.joints[j].nv):
            names[k] = model.names[j]
    if not np.all(np.isfinite(mass)):
        raise URDFError(
            path,
            "the mass matrix at q = 0 is not finite: masses, inertias or lengths are too large",
            fix="check the <mass>, <inertia> and <origin> values (units are kg, kg·m² and m)",
        )
    diagonal = np.diag(mass)
    scale = float(diagonal.max())
    empty = [k for k in range(model.nv) if not diagonal[k] > SINGULAR_TOLERANCE * scale]
    if empty:
        joints = ", ".join(repr(names[k]) for k in empty)
        raise URDFError(
            path,
            f"{'joints' if len(empty) > 1 else 'joint'} {joints} {'move' if len(empty) > 1 else 'moves'} no mass "
            f"at q = 0 (diagonal of the mass matrix {diagonal[empty[0]]:.3g}, largest {scale:.3g}): the links "
            "carried have no <inertial>, zero or negligible mass and inertia, or their mass lies on the joint's "
            "axis, so the mass matrix is singular",
            fix="give the link after the joint an <inertial> with a mass and an inertia, or make the joint fixed",
        )
    values, vectors = np.linalg.eigh(mass)
    if not values[0] > SINGULAR_TOLERANCE * values[-1]:
        direction = np.abs(vectors[:, 0])
        involved = [names[k] for k in range(model.nv) if direction[k] > 0.1 * direction.max()]
        raise URDFError(
            path,
            f"the mass matrix at q = 0 is singular or nearly so (smallest eigenvalue {values[0]:.3g}, largest "
            f"{values[-1]:.3g}): joints {', '.join(repr(name) for name in involved)} can move together without "
            "moving any mass, or the masses, inertias and lengths differ by too many orders of magnitude",
            fix="give the links between these joints an <inertial> with a mass and an inertia, or correct the "
            "values (units are kg, kg·m² and m)",
        )


def check_urdf(path: str | Path) -> None:
    """Find the usual mistakes of a URDF and explain them.

    Checks what Pinocchio's parser reads, with the parser's rules for numbers:

    - the file is XML with a named ``<robot>`` root of a version the parser reads;
    - links and joints have unique names, joint types are known, and every joint's parent and
      child exist and form one tree;
    - every ``<inertial>`` has a ``<mass value>`` >= 0 and an ``<inertia>`` with its six
      moments, and every ``<origin>``, ``<axis>``, ``<limit>``, ``<dynamics>``, ``<mimic>``,
      ``<calibration>``, ``<safety_controller>``, ``<geometry>`` and ``<material>`` holds
      well-formed numbers;
    - revolute and prismatic joints have a ``<limit>`` with lower <= upper, effort and velocity
      limits are >= 0, and joint axes are not zero;
    - the inertia tensor of every link that moves is physically possible: positive
      semi-definite, with principal moments that satisfy the triangle inequality
      (I1 + I2 >= I3). The principal moments do not depend on the rotation of the inertial
      ``<origin>``, so the check holds about the centre of mass in any frame. Links rigidly
      attached to the fixed base do not enter the dynamics and are not checked.

    A link with zero mass and a non-zero inertia is accepted, as Pinocchio accepts it, with an
    :class:`InertiaWarning` (engines treat it differently); massless links without
    ``<inertial>`` are common. A ``<mimic>`` must name a joint of the file.

    Args:
        path: The URDF file.

    Raises:
        URDFError: What is wrong, where, and how to fix it, with the line where it is known.
        ModelError: A floating or planar joint.
    """
    path = Path(path)
    root, lines = _parse(path)
    document = _Document(path, lines)
    document.check(root)


class _Document:
    """One parsed URDF: its checks, and errors that point at the line of an element."""

    def __init__(self, path: Path, lines: dict[ET.Element, int]) -> None:
        self.path = path
        self.lines = lines

    def error(self, element: ET.Element | None, problem: str, fix: str = "") -> URDFError:
        line = self.lines.get(element) if element is not None else None
        return URDFError(self.path, problem, line=line, fix=fix)

    # ---------------------------------------------------------------- the whole file
    def check(self, root: ET.Element) -> None:
        _check_root(self, root)
        materials: set[str] = set()
        for material in root.findall("material"):
            name = self.material(material, "robot")
            if material.find("color") is None and material.find("texture") is None:
                raise self.error(
                    material,
                    f"material {name!r} has neither a <color> nor a <texture>",
                    fix='add <color rgba="red green blue alpha"/> with numbers from 0 to 1',
                )
            if name in materials:
                raise self.error(
                    material, f"material {name!r} is defined twice", fix="rename one or remove the duplicate"
                )
            materials.add(name)
        links: dict[str, ET.Element] = {}
        for link in root.findall("link"):
            name = link.get("name")
            if not name:
                raise self.error(link, "a <link> has no name attribute", fix='add one: <link name="link1">')
            if name in links:
                raise self.error(link, f"link {name!r} is defined twice", fix="rename one or remove the duplicate")
            links[name] = link
            self.link(link, name)
        if not links:
            raise self.error(root, "no <link> element", fix="a URDF describes at least one link")
        joints = root.findall("joint")
        parent_of: dict[str, str] = {}
        moving: set[str] = set()  # children of joints that are not fixed
        names: set[str] = set()
        for joint in joints:
            name = joint.get("name")
            if not name:
                raise self.error(joint, "a <joint> has no name attribute", fix='add one: <joint name="joint1" ...>')
            if name in names:
                raise self.error(joint, f"joint {name!r} is defined twice", fix="rename one or remove the duplicate")
            names.add(name)
            parent, child, kind = self.joint(joint, name, links)
            if child in parent_of:
                raise self.error(
                    joint,
                    f"link {child!r} is the child of two joints; a URDF must be a tree (no loops)",
                    fix=f"give link {child!r} one parent joint",
                )
            if parent == child:
                raise self.error(
                    joint, f"joint {name!r} connects link {child!r} to itself", fix="a joint joins two different links"
                )
            parent_of[child] = parent
            if kind != "fixed":
                moving.add(child)
        _check_tree(self, root, set(links), parent_of)
        _check_mimics(self, joints, names)
        for name, link in links.items():
            if self.moves(name, parent_of, moving):
                self.inertia_is_physical(link, name)

    @staticmethod
    def moves(link: str, parent_of: dict[str, str], moving: set[str]) -> bool:
        """Whether a link is carried by a joint that is not fixed (so its inertia matters)."""
        while link in parent_of:
            if link in moving:
                return True
            link = parent_of[link]
        return False

    # ---------------------------------------------------------------- links
    def link(self, link: ET.Element, name: str) -> None:
        owner = f"link {name!r}"
        inertial = link.find("inertial")
        if inertial is not None:
            self.inertial(inertial, owner)
        for kind in ("visual", "collision"):
            for element in link.findall(kind):
                self.origin(element.find("origin"), f"a <{kind}> of {owner}")
                self.geometry(element, kind, owner)
                if kind == "visual" and element.find("material") is not None:
                    self.material(element.find("material"), f"a <visual> of {owner}")

    def inertial(self, inertial: ET.Element, owner: str) -> None:
        self.origin(inertial.find("origin"), f"the <inertial> of {owner}")
        mass = inertial.find("mass")
        if mass is None:
            raise self.error(
                inertial,
                f"the <inertial> of {owner} has no <mass>",
                fix='add <mass value="..."/> [kg], or remove the <inertial> for a massless link',
            )
        value = self.required_scalar(mass, "value", owner)
        if value < 0:
            raise self.error(
                mass, f'{owner} has a negative mass {value} (<mass value="{mass.get("value")}">)', fix="use a mass >= 0"
            )
        inertia = inertial.find("inertia")
        if inertia is None:
            raise self.error(
                inertial,
                f"the <inertial> of {owner} has no <inertia>",
                fix='add <inertia ixx="..." ixy="..." ixz="..." iyy="..." iyz="..." izz="..."/> [kg·m²] '
                "(all zero for a point mass)",
            )
        for attribute in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            self.required_scalar(inertia, attribute, owner)

    def inertia_is_physical(self, link: ET.Element, name: str) -> None:
        """Refuse an inertia tensor no rigid body has (the numbers were checked before)."""
        inertial = link.find("inertial")
        if inertial is None:
            return
        inertia = inertial.find("inertia")
        if inertia is None:  # refused by inertial() before
            return
        value = {key: float(inertia.get(key, "0")) for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        mass = inertial.find("mass")
        if mass is not None and float(mass.get("value", "0")) == 0.0 and any(value.values()):
            _warn_massless_inertia(self, inertia, name)
        tensor = np.array(
            [
                [value["ixx"], value["ixy"], value["ixz"]],
                [value["ixy"], value["iyy"], value["iyz"]],
                [value["ixz"], value["iyz"], value["izz"]],
            ]
        )
        moments = np.linalg.eigvalsh(tensor)  # ascending
        tolerance = INERTIA_TOLERANCE * float(np.abs(moments).max()) + INERTIA_FLOOR
        shown = ", ".join(f"{m:.6g}" for m in moments)
        fix = (
            "correct ixx..izz (the moments about the centre of mass, in kg·m²; recompute them from the link's "
            "mass and shape, e.g. with a CAD tool)"
        )
        if moments[0] < -tolerance:
            raise self.error(
                inertia,
                f"the inertia of link {name!r} is not positive semi-definite: its principal moments are ({shown}) "
                "kg·m², and no body has a negative moment of inertia",
                fix=fix,
            )
        if moments[0] + moments[1] < moments[2] - tolerance:
            # Many published URDFs (hands, humanoids in example-robot-data) break this slightly;
            # their dynamics still compute, so it is a warning and not a refusal.
            line = self.lines.get(inertia)
            where = f"{self.path}:{line}" if line is not None else str(self.path)
            warnings.warn(
                f"URDF {where}: the principal moments of inertia of link {name!r} ({shown} kg·m²) violate the "
                f"triangle inequality: {moments[0]:.6g} + {moments[1]:.6g} < {moments[2]:.6g}, which no rigid body "
                f"can have; {fix}; for a thin rod or disc the largest moment equals the sum of the other two",
                InertiaWarning,
                stacklevel=2,
            )

    def geometry(self, element: ET.Element, kind: str, owner: str) -> None:
        where = f"a <{kind}> of {owner}"
        geometry = element.find("geometry")
        if geometry is None:
            raise self.error(
                element, f"{where} has no <geometry>", fix='add one, e.g. <geometry><sphere radius="0.05"/></geometry>'
            )
        shapes = list(geometry)
        if not shapes:
            raise self.error(
                geometry, f"the <geometry> of {where} is empty", fix=f"give it one of <{'>, <'.join(GEOMETRY_SHAPES)}>"
            )
        shape = shapes[0]  # the parser reads the first child only
        if shape.tag not in GEOMETRY_SHAPES:
            raise self.error(
                shape,
                f"the <geometry> of {where} is a <{shape.tag}>, which Pinocchio's URDF parser does not read",
                fix=f"use one of <{'>, <'.join(GEOMETRY_SHAPES)}>",
            )
        what = f"the <{shape.tag}> of {where}"
        if shape.tag == "mesh":
            if not shape.get("filename"):
                raise self.error(
                    shape, f"{what} has no filename", fix='add filename="package://.../mesh.stl" or a file path'
                )
            self.vector(shape, "scale", where)
            return
        sizes = {"box": ("size",), "sphere": ("radius",), "cylinder": ("radius", "length")}[shape.tag]
        for attribute in sizes:
            if attribute == "size":
                values = self.vector(shape, attribute, where, required=True) or []
            else:
                values = [self.required_scalar(shape, attribute, where)]
            if min(values) < 0:
                raise self.error(
                    shape, f'{what}: {attribute}="{shape.get(attribute)}" is negative', fix="sizes are >= 0 [m]"
                )

    def material(self, material: ET.Element, owner: str) -> str:
        name = material.get("name")
        if name is None:  # the parser drops the visual; an empty name is accepted
            raise self.error(material, f"a <material> of {owner} has no name", fix='add one: <material name="grey">')
        color = material.find("color")
        if color is not None:
            rgba = self.vector(color, "rgba", f"material {name!r}", count=4, required=True)
            if not all(0.0 <= channel <= 1.0 for channel in rgba):
                raise self.error(
                    color,
                    f'material {name!r}: rgba="{color.get("rgba")}" is outside 0..1',
                    fix="write red, green, blue and alpha as numbers from 0 to 1",
                )
        return name

    # ---------------------------------------------------------------- joints
    def joint(self, joint: ET.Element, name: str, links: dict[str, ET.Element]) -> tuple[str, str, str]:
        """Check one joint; return its parent link, child link and type."""
        owner = f"joint {name!r}"
        kind = joint.get("type")
        if kind is None:
            raise self.error(
                joint, f"{owner} has no type", fix=f'add type="..." with one of {", ".join(URDF_JOINT_TYPES)}'
            )
        if kind not in URDF_JOINT_TYPES:
            raise self.error(joint, f"{owner} has type {kind!r}", fix=f"use one of {', '.join(URDF_JOINT_TYPES)}")
        if kind in ("floating", "planar"):
            raise ModelError(
                f"{self.path}: joint {name!r} is {kind}; nasmc controls fixed-base arms with revolute, "
                "continuous and prismatic joints: make it fixed, or describe the arm from its base link on"
            )
        ends = {}
        for end in ("parent", "child"):
            element = joint.find(end)
            link = element.get("link") if element is not None else None
            if not link:
                raise self.error(
                    joint if element is None else element,
                    f"{owner} has no <{end} link=...>",
                    fix=f'add <{end} link="..."/> naming the {end} link',
                )
            if link not in links:
                raise self.error(
                    element,
                    f"{owner} names {end} link {link!r}, which is not defined",
                    fix=f'define <link name="{link}"> or correct the name',
                )
            ends[end] = link
        self.origin(joint.find("origin"), owner)
        if kind != "fixed":
            self.axis(joint.find("axis"), owner)
        self.limit(joint, kind, owner)
        for tag, attributes in (
            ("dynamics", ("damping", "friction")),
            ("calibration", ("rising", "falling")),
            ("mimic", ("multiplier", "offset")),
            ("safety_controller", ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")),
        ):
            element = joint.find(tag)
            if element is None:
                continue
            for attribute in attributes:
                if attribute == "k_velocity":
                    value = self.required_scalar(element, attribute, owner)
                else:
                    value = self.scalar(element, attribute, owner)
                if tag == "dynamics" and value is not None and value < 0:
                    raise self.error(
                        element,
                        f'<dynamics {attribute}="{element.get(attribute)}"> of {owner} is negative',
                        fix=f"{attribute} is >= 0",
                    )
            if tag == "mimic" and not element.get("joint"):
                raise self.error(element, f"the <mimic> of {owner} names no joint", fix='add joint="..."')
        return ends["parent"], ends["child"], kind

    def axis(self, axis: ET.Element | None, owner: str) -> None:
        if axis is None:
            return  # the parser uses (1, 0, 0)
        xyz = self.vector(axis, "xyz", owner, required=True)
        length = math.sqrt(sum(c * c for c in xyz))
        if not length >= 1e-6:
            raise self.error(
                axis,
                f'the <axis xyz="{axis.get("xyz")}"> of {owner} is (nearly) zero, so the joint moves nothing',
                fix='give the direction of the joint axis as a unit vector, e.g. xyz="0 0 1"',
            )

    def limit(self, joint: ET.Element, kind: str, owner: str) -> None:
        limit = joint.find("limit")
        if limit is None:
            if kind in ("revolute", "prismatic"):
                raise self.error(
                    joint,
                    f"{owner} is {kind} but has no <limit>",
                    fix='add <limit lower="..." upper="..." effort="..." velocity="..."/>'
                    + (' or use type="continuous" for a joint that turns without end' if kind == "revolute" else ""),
                )
            return
        lower = self.scalar(limit, "lower", owner, default=0.0)
        upper = self.scalar(limit, "upper", owner, default=0.0)
        for attribute in ("effort", "velocity"):
            value = self.required_scalar(limit, attribute, owner)
            if value < 0:
                raise self.error(
                    limit,
                    f'<limit {attribute}="{limit.get(attribute)}"> of {owner} is negative',
                    fix=f"the {attribute} limit is a magnitude >= 0 (0 means none is given)",
                )
        if kind in ("revolute", "prismatic") and lower is not None and upper is not None and lower > upper:
            raise self.error(
                limit,
                f"{owner} has lower limit {lower:g} > upper limit {upper:g}",
                fix="swap them (a missing lower or upper limit is 0)",
            )

    # ---------------------------------------------------------------- numbers
    def origin(self, origin: ET.Element | None, owner: str) -> None:
        if origin is not None:
            self.vector(origin, "xyz", owner)
            self.vector(origin, "rpy", owner)

    def required_scalar(self, element: ET.Element, attribute: str, owner: str) -> float:
        """One number that must be given, read as Pinocchio's parser reads it."""
        value = self.scalar(element, attribute, owner)
        if value is None:
            raise self.error(
                element, f"<{element.tag}> of {owner} has no {attribute} attribute", fix=f'add {attribute}="..."'
            )
        return value

    def scalar(self, element: ET.Element, attribute: str, owner: str, *, default: float | None = None) -> float | None:
        """One number, read as Pinocchio's parser reads it; ``default`` when absent."""
        text = element.get(attribute)
        if text is None:
            return default
        where = f'<{element.tag} {attribute}="{text}"> of {owner}'
        token = text.lstrip(_LEADING_SPACE)
        if token != token.rstrip():
            raise self.error(
                element,
                f"{where} ends with white space, which Pinocchio's URDF parser cannot read",
                fix="remove the spaces after the number",
            )
        if len(token.split()) > 1:
            raise self.error(
                element, f"{where} holds {len(token.split())} values, expected one number", fix="give one number"
            )
        return self.number(element, where, token, "is not a number")

    def vector(
        self, element: ET.Element, attribute: str, owner: str, *, count: int = 3, required: bool = False
    ) -> list[float] | None:
        """Numbers separated by spaces, read as Pinocchio's parser reads them; None when absent."""
        text = element.get(attribute)
        if text is None:
            if required:
                raise self.error(
                    element,
                    f"<{element.tag}> of {owner} has no {attribute} attribute",
                    fix=f'add {attribute}="..." with {count} numbers',
                )
            return None
        where = f'<{element.tag} {attribute}="{text}"> of {owner}'
        values = [self.number(element, where, token, "is not a list of numbers") for token in text.split(" ") if token]
        if len(values) != count:
            raise self.error(
                element,
                f"{where} must hold {count} finite numbers, it holds {len(values)}",
                fix=f"write {count} numbers separated by spaces",
            )
        return values

    def number(self, element: ET.Element, where: str, token: str, problem: str) -> float:
        if not _NUMBER.fullmatch(token):
            if token.lower().lstrip("+-") in ("nan", "inf", "infinity"):
                raise self.error(element, f"{where} is not finite", fix="use a finite number")
            raise self.error(element, f"{where} {problem}", fix=_NUMBER_FIX)
        value = float(token)
        if not math.isfinite(value):
            raise self.error(element, f"{where} is too large to be represented", fix="use a smaller value")
        if value == 0.0 and re.search("[1-9]", re.split("[eE]", token)[0]):
            raise self.error(element, f"{where} is too small to be represented", fix="write 0, or a larger value")
        return value


def _check_root(document: _Document, root: ET.Element) -> None:
    """The ``<robot>`` element: its tag, its name and a version the parser reads."""
    if root.tag != "robot":
        raise document.error(
            root, f"the root element is <{root.tag}>, expected <robot>", fix='wrap the file in <robot name="...">'
        )
    if not root.get("name"):
        raise document.error(root, "the <robot> has no name attribute", fix='add one: <robot name="my_arm">')
    version = root.get("version")
    if version is not None and not _VERSION.fullmatch(version):
        raise document.error(
            root,
            f'<robot version="{version}">: Pinocchio\'s URDF parser reads version 1.x only',
            fix='write version="1.0" or remove the attribute',
        )


def _check_tree(document: _Document, root: ET.Element, links: set[str], parent_of: dict[str, str]) -> None:
    """One connected tree: one root and no loop."""
    roots = links - set(parent_of)
    if not roots:
        raise document.error(root, "the joints form a loop: every link has a parent", fix="a URDF must be a tree")
    if len(roots) > 1:
        raise document.error(
            root,
            f"{len(roots)} links have no parent ({', '.join(sorted(roots))}); a URDF must be one connected tree",
            fix="connect every link but the base to a parent with a <joint>",
        )
    for child in parent_of:  # a loop not through the root
        seen = {child}
        link = child
        while link in parent_of:
            link = parent_of[link]
            if link in seen:
                raise document.error(root, f"the joints form a loop through link {link!r}", fix="a URDF must be a tree")
            seen.add(link)


def _check_mimics(document: _Document, joints: list[ET.Element], names: set[str]) -> None:
    """Refuse a ``<mimic>`` that names a joint the file does not define."""
    for joint in joints:
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") not in names:
            raise document.error(
                mimic,
                f"joint {joint.get('name')!r} mimics joint {mimic.get('joint')!r}, which is not defined",
                fix="correct the <mimic joint=...> name or remove the <mimic>",
            )


def _warn_massless_inertia(document: _Document, inertia: ET.Element, name: str) -> None:
    """Warn about a link with zero mass but a non-zero inertia (engines disagree on it)."""
    line = document.lines.get(inertia)
    where = f"{document.path}:{line}" if line is not None else str(document.path)
    warnings.warn(
        f"URDF {where}: link {name!r} has zero mass but a non-zero inertia; no rigid body has that, and "
        "engines differ (Drake substitutes 1 kg, MuJoCo drops the inertia); nasmc keeps the inertia as "
        "written (Pinocchio does); give the link its mass, or zero its inertia",
        InertiaWarning,
        stacklevel=4,
    )


def _parse(path: Path) -> tuple[ET.Element, dict[ET.Element, int]]:
    """Parse XML with expat; return the root and the line where each element starts."""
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
        raise URDFError(path, problem, line=error.lineno, fix="correct the XML syntax at that line") from None
    except OSError as error:
        raise URDFError(path, f"cannot be read ({error.strerror})") from None
    return builder.close(), lines


class _Log:
    """Text written to the standard error stream while it was captured."""

    text = ""


# One capture at a time: the standard error stream is shared by the whole process.
_CAPTURE_LOCK = threading.Lock()


@contextlib.contextmanager
def _captured_stderr() -> Iterator[_Log]:
    """Capture what C++ code (urdfdom's console_bridge) writes to file descriptor 2.

    Where the descriptor cannot be redirected, nothing is captured and the log stays empty.
    """
    log = _Log()
    with _CAPTURE_LOCK, tempfile.TemporaryFile() as capture:
        try:
            if sys.stderr is not None:
                sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError):
            yield log
            return
        try:
            os.dup2(capture.fileno(), 2)
            yield log
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            log.text = capture.read().decode("utf-8", errors="replace")


def _parser_errors(log: str) -> list[str]:
    """The messages of the ``Error:`` lines urdfdom logged, without their source locations."""
    return [line.split("Error:", 1)[1].strip() for line in log.splitlines() if line.lstrip().startswith("Error:")]


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return text[0] if text else type(error).__name__


__all__ = [
    "GEOMETRY_SHAPES",
    "INERTIA_FLOOR",
    "INERTIA_TOLERANCE",
    "SINGULAR_TOLERANCE",
    "URDF_JOINT_TYPES",
    "InertiaWarning",
    "MissingMeshWarning",
    "check_model",
    "check_urdf",
    "example_robot_data_share",
    "load_urdf_model",
]
