"""URDF checks of the file's structure: the ``<robot>`` root, unique names, and one tree of links.

:func:`check_document` runs every check of :mod:`nasmc.model.urdf` on a parsed file, element by
element (materials, links, joints), then the tree (one root, no loop), the mimic joints, and the
inertia of every link that moves (links rigidly attached to the fixed base do not enter the
dynamics and are not checked).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import xml.parsers.expat
from pathlib import Path

from ..errors import URDFError
from .urdf_geometry import check_material
from .urdf_joints import check_joint, check_mimics
from .urdf_links import check_inertia_is_physical, check_link
from .urdf_numbers import UrdfDocument

# Version attribute values urdfdom accepts.
_VERSION = re.compile(r"\s*0*1\.[0-9]+")


def check_document(document: UrdfDocument, root: ET.Element) -> None:
    """Every check of a parsed URDF, in the order a reader meets the problems.

    Raises:
        URDFError: The first problem found, with its line and the fix.
        ModelError: A floating or planar joint.
    """
    check_root(document, root)
    _check_not_xacro(document, root)
    _check_materials(document, root)
    links = _check_links(document, root)
    joints = root.findall("joint")
    parent_of, moving, names = _check_joints(document, joints, links)
    check_tree(document, root, set(links), parent_of)
    check_mimics(document, joints, names)
    for name, link in links.items():
        if moves(name, parent_of, moving):
            check_inertia_is_physical(document, link, name)


def _check_not_xacro(document: UrdfDocument, root: ET.Element) -> None:
    """Refuse a xacro file (macros, ``${...}`` and ``$(...)`` expressions): it must be expanded first."""
    for element in root.iter():
        expressions = [value for value in element.attrib.values() if "${" in value or "$(" in value]
        if element.tag.startswith("xacro:") or expressions:
            what = f"<{element.tag}>" if element.tag.startswith("xacro:") else f"the expression {expressions[0]!r}"
            raise document.error(
                element,
                f"is a xacro file ({what}), not a URDF",
                fix="expand it first: xacro FILE > arm.urdf (in ROS 2: ros2 run xacro xacro FILE > arm.urdf)",
            )


def _check_materials(document: UrdfDocument, root: ET.Element) -> None:
    """The materials defined at the top level: each named once, with a colour or a texture."""
    materials: set[str] = set()
    for material in root.findall("material"):
        name = check_material(document, material, "robot")
        if material.find("color") is None and material.find("texture") is None:
            raise document.error(
                material,
                f"material {name!r} has neither a <color> nor a <texture>",
                fix='add <color rgba="red green blue alpha"/> with numbers from 0 to 1',
            )
        if name in materials:
            raise document.error(
                material, f"material {name!r} is defined twice", fix="rename one or remove the duplicate"
            )
        materials.add(name)


def _check_links(document: UrdfDocument, root: ET.Element) -> dict[str, ET.Element]:
    """Every ``<link>``, named once and checked; returns them by name."""
    links: dict[str, ET.Element] = {}
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise document.error(link, "a <link> has no name attribute", fix='add one: <link name="link1">')
        if name in links:
            raise document.error(link, f"link {name!r} is defined twice", fix="rename one or remove the duplicate")
        links[name] = link
        check_link(document, link, name)
    if not links:
        raise document.error(root, "no <link> element", fix="a URDF describes at least one link")
    return links


def _check_joints(
    document: UrdfDocument, joints: list[ET.Element], links: dict[str, ET.Element]
) -> tuple[dict[str, str], set[str], set[str]]:
    """Every ``<joint>``, named once and checked; returns each link's parent, the moving links and the names."""
    parent_of: dict[str, str] = {}
    moving: set[str] = set()  # children of joints that are not fixed
    names: set[str] = set()
    for joint in joints:
        name = joint.get("name")
        if not name:
            raise document.error(joint, "a <joint> has no name attribute", fix='add one: <joint name="joint1" ...>')
        if name in names:
            raise document.error(joint, f"joint {name!r} is defined twice", fix="rename one or remove the duplicate")
        names.add(name)
        parent, child, kind = check_joint(document, joint, name, links)
        if child in parent_of:
            raise document.error(
                joint,
                f"link {child!r} is the child of two joints; a URDF must be a tree (no loops)",
                fix=f"give link {child!r} one parent joint",
            )
        if parent == child:
            raise document.error(
                joint, f"joint {name!r} connects link {child!r} to itself", fix="a joint joins two different links"
            )
        parent_of[child] = parent
        if kind != "fixed":
            moving.add(child)
    return parent_of, moving, names


def moves(link: str, parent_of: dict[str, str], moving: set[str]) -> bool:
    """Whether a link is carried by a joint that is not fixed (so its inertia matters)."""
    while link in parent_of:
        if link in moving:
            return True
        link = parent_of[link]
    return False


def check_root(document: UrdfDocument, root: ET.Element) -> None:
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


def check_tree(document: UrdfDocument, root: ET.Element, links: set[str], parent_of: dict[str, str]) -> None:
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


def parse_xml(path: Path) -> tuple[ET.Element, dict[ET.Element, int]]:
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
