"""URDF checks of joints and their limits: known types, existing links, axes, limits, dynamics, mimics."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from ..errors import ModelError
from .urdf_numbers import UrdfDocument

#: The name of Pinocchio's root joint (the fixed world); a moving URDF joint may not have it.
PINOCCHIO_ROOT = "universe"
#: Joint types of the URDF specification.
URDF_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


def _check_kind_and_name(document: UrdfDocument, joint: ET.Element, name: str, kind: str) -> None:
    """Refuse a floating or planar joint, and a moving joint named like Pinocchio's root (joint 0)."""
    if kind in ("floating", "planar"):
        raise ModelError(
            f"{document.path}: joint {name!r} is {kind}; nasmc controls fixed-base arms with revolute, "
            "continuous and prismatic joints: make it fixed, or describe the arm from its base link on"
        )
    if name == PINOCCHIO_ROOT and kind != "fixed":
        raise document.error(
            joint,
            f"joint {name!r} has the name Pinocchio gives the fixed world (joint 0), so locking and frame lookups "
            "would find the world instead",
            fix="rename the joint (e.g. universe_joint)",
        )


def check_joint(
    document: UrdfDocument, joint: ET.Element, name: str, links: dict[str, ET.Element]
) -> tuple[str, str, str]:
    """Check one joint; return its parent link, child link and type."""
    owner = f"joint {name!r}"
    kind = joint.get("type")
    if kind is None:
        raise document.error(
            joint, f"{owner} has no type", fix=f'add type="..." with one of {", ".join(URDF_JOINT_TYPES)}'
        )
    if kind not in URDF_JOINT_TYPES:
        raise document.error(joint, f"{owner} has type {kind!r}", fix=f"use one of {', '.join(URDF_JOINT_TYPES)}")
    _check_kind_and_name(document, joint, name, kind)
    ends = {}
    for end in ("parent", "child"):
        element = joint.find(end)
        link = element.get("link") if element is not None else None
        if not link:
            raise document.error(
                joint if element is None else element,
                f"{owner} has no <{end} link=...>",
                fix=f'add <{end} link="..."/> naming the {end} link',
            )
        if link not in links:
            raise document.error(
                element,
                f"{owner} names {end} link {link!r}, which is not defined",
                fix=f'define <link name="{link}"> or correct the name',
            )
        ends[end] = link
    document.origin(joint.find("origin"), owner)
    if kind != "fixed":
        check_axis(document, joint.find("axis"), owner)
    check_limit(document, joint, kind, owner)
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
                value = document.required_scalar(element, attribute, owner)
            else:
                value = document.scalar(element, attribute, owner)
            if tag == "dynamics" and value is not None and value < 0:
                raise document.error(
                    element,
                    f'<dynamics {attribute}="{element.get(attribute)}"> of {owner} is negative',
                    fix=f"{attribute} is >= 0",
                )
        if tag == "mimic" and not element.get("joint"):
            raise document.error(element, f"the <mimic> of {owner} names no joint", fix='add joint="..."')
    return ends["parent"], ends["child"], kind


def check_axis(document: UrdfDocument, axis: ET.Element | None, owner: str) -> None:
    """A joint's ``<axis>``: three numbers, not (nearly) zero."""
    if axis is None:
        return  # the parser uses (1, 0, 0)
    xyz = document.vector(axis, "xyz", owner, required=True)
    length = math.sqrt(sum(c * c for c in xyz))
    if not length >= 1e-6:
        raise document.error(
            axis,
            f'the <axis xyz="{axis.get("xyz")}"> of {owner} is (nearly) zero, so the joint moves nothing',
            fix='give the direction of the joint axis as a unit vector, e.g. xyz="0 0 1"',
        )


def check_limit(document: UrdfDocument, joint: ET.Element, kind: str, owner: str) -> None:
    """A joint's ``<limit>``: required for revolute and prismatic joints, lower <= upper, effort and velocity >= 0."""
    limit = joint.find("limit")
    if limit is None:
        if kind in ("revolute", "prismatic"):
            raise document.error(
                joint,
                f"{owner} is {kind} but has no <limit>",
                fix='add <limit lower="..." upper="..." effort="..." velocity="..."/>'
                + (' or use type="continuous" for a joint that turns without end' if kind == "revolute" else ""),
            )
        return
    lower = document.scalar(limit, "lower", owner, default=0.0)
    upper = document.scalar(limit, "upper", owner, default=0.0)
    for attribute in ("effort", "velocity"):
        value = document.required_scalar(limit, attribute, owner)
        if value < 0:
            raise document.error(
                limit,
                f'<limit {attribute}="{limit.get(attribute)}"> of {owner} is negative',
                fix=f"the {attribute} limit is a magnitude >= 0 (0 means none is given)",
            )
    if kind in ("revolute", "prismatic") and lower is not None and upper is not None and lower > upper:
        raise document.error(
            limit,
            f"{owner} has lower limit {lower:g} > upper limit {upper:g}",
            fix="swap them (a missing lower or upper limit is 0)",
        )


def check_mimics(document: UrdfDocument, joints: list[ET.Element], names: set[str]) -> None:
    """Refuse a ``<mimic>`` that names a joint the file does not define."""
    for joint in joints:
        mimic = joint.find("mimic")
        if mimic is not None and mimic.get("joint") not in names:
            raise document.error(
                mimic,
                f"joint {joint.get('name')!r} mimics joint {mimic.get('joint')!r}, which is not defined",
                fix="correct the <mimic joint=...> name or remove the <mimic>",
            )
