"""URDF checks of geometry and materials: shapes the parser reads, sizes >= 0, colours in 0..1."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from .urdf_numbers import UrdfDocument

#: Geometry shapes that Pinocchio's URDF parser reads (it drops a visual with any other shape).
GEOMETRY_SHAPES = ("box", "cylinder", "sphere", "mesh")


def check_geometry(document: UrdfDocument, element: ET.Element, kind: str, owner: str) -> None:
    """A ``<visual>`` or ``<collision>``'s geometry: one shape the parser reads, sizes >= 0 [m]."""
    where = f"a <{kind}> of {owner}"
    geometry = element.find("geometry")
    if geometry is None:
        raise document.error(
            element, f"{where} has no <geometry>", fix='add one, e.g. <geometry><sphere radius="0.05"/></geometry>'
        )
    shapes = list(geometry)
    if not shapes:
        raise document.error(
            geometry, f"the <geometry> of {where} is empty", fix=f"give it one of <{'>, <'.join(GEOMETRY_SHAPES)}>"
        )
    shape = shapes[0]  # the parser reads the first child only
    if shape.tag not in GEOMETRY_SHAPES:
        raise document.error(
            shape,
            f"the <geometry> of {where} is a <{shape.tag}>, which Pinocchio's URDF parser does not read",
            fix=f"use one of <{'>, <'.join(GEOMETRY_SHAPES)}>",
        )
    what = f"the <{shape.tag}> of {where}"
    if shape.tag == "mesh":
        if not shape.get("filename"):
            raise document.error(
                shape, f"{what} has no filename", fix='add filename="package://.../mesh.stl" or a file path'
            )
        document.vector(shape, "scale", where)
        return
    sizes = {"box": ("size",), "sphere": ("radius",), "cylinder": ("radius", "length")}[shape.tag]
    for attribute in sizes:
        if attribute == "size":
            values = document.vector(shape, attribute, where, required=True) or []
        else:
            values = [document.required_scalar(shape, attribute, where)]
        if min(values) < 0:
            raise document.error(
                shape, f'{what}: {attribute}="{shape.get(attribute)}" is negative', fix="sizes are >= 0 [m]"
            )


def check_material(document: UrdfDocument, material: ET.Element, owner: str) -> str:
    """A ``<material>``: a name, and an rgba colour from 0 to 1 if given; returns the name."""
    name = material.get("name")
    if name is None:  # the parser drops the visual; an empty name is accepted
        raise document.error(material, f"a <material> of {owner} has no name", fix='add one: <material name="grey">')
    color = material.find("color")
    if color is not None:
        rgba = document.vector(color, "rgba", f"material {name!r}", count=4, required=True)
        if not all(0.0 <= channel <= 1.0 for channel in rgba):
            raise document.error(
                color,
                f'material {name!r}: rgba="{color.get("rgba")}" is outside 0..1',
                fix="write red, green, blue and alpha as numbers from 0 to 1",
            )
    return name
