"""A small, safe XML reader for robot descriptions: elements with their line numbers.

Namespaces are not processed (as in Pinocchio's own reader), so an attribute with an
undeclared prefix (``drake:acceleration``) is read as a plain attribute and reported, not a
parse error. DTD entity declarations are refused: Pinocchio does not expand them, so the
model it would build is not the one the text means (and they allow "billion laughs" files).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from xml.parsers import expat

#: Deepest element nesting accepted (a URDF needs about 6 levels).
MAX_XML_DEPTH = 100


@dataclass
class Element:
    """One XML element: tag, attributes, child elements and the line it starts on."""

    tag: str
    attrib: dict[str, str]
    line: int
    children: list[Element] = field(default_factory=list)

    def findall(self, tag: str) -> list[Element]:
        """The direct children with this tag."""
        return [child for child in self.children if child.tag == tag]


@dataclass
class XMLDocument:
    """The root element and the namespace prefixes used without a declaration."""

    root: Element
    undeclared_prefixes: dict[str, int]  # prefix -> first line where it is used


class XMLRefused(ValueError):
    """The text is not XML that pinadapt reads; the message says why and where."""


def parse_xml(data: bytes, max_top: tuple[str, int, str] | None = None) -> XMLDocument:
    """Parse ``data`` into elements (no text, comments or processing instructions kept).

    Args:
        data: the document.
        max_top: (tag, n, name): stop as soon as the root has more than n children of this
            tag, so a huge file is refused without being read whole (name names the limit).

    Raises:
        XMLRefused: malformed XML, a DTD entity declaration, nesting deeper than
            :data:`MAX_XML_DEPTH`, or more top-level elements than ``max_top`` allows.

    """
    parser = expat.ParserCreate()  # no namespace_separator: prefixes stay in the names
    stack: list[Element] = []
    roots: list[Element] = []
    declared = {"xml", "xmlns"}
    used: dict[str, int] = {}
    count = 0

    def note_prefix(name: str, line: int) -> None:
        if ":" in name:
            used.setdefault(name.split(":", 1)[0], line)

    def start(tag: str, attrib: dict[str, str]) -> None:
        line = parser.CurrentLineNumber
        if len(stack) >= MAX_XML_DEPTH:
            raise XMLRefused(f"elements nested more than {MAX_XML_DEPTH} deep (line {line})")
        if max_top is not None and len(stack) == 1 and tag == max_top[0]:
            nonlocal count
            count += 1
            if count > max_top[1]:
                raise XMLRefused(
                    f"has more than {max_top[1]} <{tag}> elements (line {line}); pinadapt "
                    f"loads at most {max_top[1]} ({max_top[2]})"
                )
        note_prefix(tag, line)
        for name in attrib:
            if name.startswith("xmlns:"):
                declared.add(name[6:])
            elif name != "xmlns":
                note_prefix(name, line)
        element = Element(tag, attrib, line)
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end(tag: str) -> None:
        stack.pop()

    def entity(name: str, *args) -> None:
        raise XMLRefused(
            f"DTD entity declaration {name!r} (line {parser.CurrentLineNumber}): entities "
            "are not supported (Pinocchio does not expand them); write the values out"
        )

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.EntityDeclHandler = entity
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    try:
        parser.Parse(data, True)
    except expat.ExpatError as err:
        raise XMLRefused(f"malformed XML: {err}{_encoding_hint(data, err)}") from None
    undeclared = {p: line for p, line in used.items() if p not in declared}
    return XMLDocument(roots[0], undeclared)


def _encoding_hint(data: bytes, err: expat.ExpatError) -> str:
    """Why expat found an invalid token, when the cause is bytes that are not UTF-8 in a
    file that declares no other encoding.
    """
    if err.code != expat.errors.codes[expat.errors.XML_ERROR_INVALID_TOKEN]:
        return ""
    head = data[:200].lower()
    if b"encoding=" in head and not re.search(rb"encoding=[\"']utf-?8[\"']", head):
        return ""
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as bad:
        line = data.count(b"\n", 0, bad.start) + 1
        return (
            f" (byte {data[bad.start]:#04x} at line {line} is not UTF-8: save the file as "
            "UTF-8 or declare its encoding)"
        )
    return ""
