"""Numbers in a URDF, read exactly as Pinocchio's URDF parser (urdfdom) reads them, with errors at their line.

urdfdom reads numbers with C++ stream extraction: ASCII digits with an optional sign and exponent,
leading white space skipped, nothing after the number. Python's ``float`` accepts more (``nan``,
``1_000``, trailing spaces), so a file that Python reads can be one the parser drops an element of.
:class:`UrdfDocument` holds a parsed file and reads its numbers by the parser's rules.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

from ..errors import URDFError

# A number as urdfdom reads it (C++ stream extraction): ASCII digits, optional sign and exponent.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NUMBER_FIX = "write a decimal number such as 0.5, -2 or 1e-3 (no units, commas or underscores)"
# Whitespace that C++ stream extraction skips before a number.
_LEADING_SPACE = " \t\n\r\v\f"


class UrdfDocument:
    """One parsed URDF: errors that point at an element's line, and numbers read as the parser reads them."""

    def __init__(self, path: Path, lines: dict[ET.Element, int]) -> None:
        """A parsed file and the line where each of its elements starts."""
        self.path = path
        self.lines = lines

    def error(self, element: ET.Element | None, problem: str, fix: str = "") -> URDFError:
        """A URDFError about an element, with its line."""
        line = self.lines.get(element) if element is not None else None
        return URDFError(self.path, problem, line=line, fix=fix)

    def origin(self, origin: ET.Element | None, owner: str) -> None:
        """An ``<origin>``'s xyz and rpy, if it has them."""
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
        """One token as a finite number the parser can represent."""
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
