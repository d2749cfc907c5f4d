"""A safety pass over SVG bytes before svgelements sees them.

svgelements parses with ``xml.etree`` (expat), which expands internal entities, and inlines
``<use>`` references recursively. So before parsing we refuse, with an :class:`InputError`:
entity declarations (billion-laughs and external-entity attacks), a DOCTYPE with an internal
subset, external entity references, malformed XML (with its line number), absurd nesting,
``<use>`` chains that would expand into millions of elements or loop, and documents that
cost more than ``MAX_SVG_NUMBERS`` (400 000) to read after ``<use>`` expansion, counting
each number in ``d`` and ``points`` attributes once and each shape element as
``SHAPE_COST`` (20) numbers: svgelements spends some 25 µs a number and 0.3 ms a shape, so
this bounds a load to about 20 s on a laptop (``tests/io/bench_svg_load.py`` measures the
worst cases). A larger drawing is best simplified first. Nothing is ever
fetched: expat never loads external DTDs here, ``<use>`` only resolves local ``#id``
references, and ``<image>`` elements are never loaded (we read shapes only).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from xml.parsers import expat

from ..core.errors import InputError

__all__ = ["check_svg_bytes", "SvgRoot", "MAX_SVG_BYTES", "MAX_SVG_NUMBERS", "SHAPE_COST"]

MAX_SVG_BYTES = 50 * 2**20
MAX_DEPTH = 500
MAX_EXPANDED = 200_000
MAX_SVG_NUMBERS = 400_000
SHAPE_COST = 20
_SHAPES = {"path", "polyline", "polygon", "circle", "ellipse", "rect", "line"}
_NUMBER = re.compile(r"[0-9]+\.?[0-9]*|\.[0-9]+")  # each coordinate holds exactly one

_XLINK = "http://www.w3.org/1999/xlink"


class _Refused(Exception):
    pass


@dataclass
class SvgRoot:
    """What the safety pass learned about the root element."""

    attributes: dict = field(default_factory=dict)


@dataclass
class _Node:
    href: str | None
    cost: int = 0  # numbers in its d / points attributes, plus SHAPE_COST for a shape
    children: list = field(default_factory=list)


def check_svg_bytes(data: bytes) -> SvgRoot:
    """Raise :class:`InputError` unless ``data`` is well-formed, entity-free, bounded SVG."""
    if len(data) > MAX_SVG_BYTES:
        raise InputError(f"the SVG is larger than {MAX_SVG_BYTES // 2**20} MiB")
    if b"<!entity" in data.lower():
        raise InputError("the SVG declares XML entities (<!ENTITY), which are refused "
                         "for safety; remove the DOCTYPE")
    root = SvgRoot()
    top = _Node(None)
    stack = [top]
    ids: dict[str, _Node] = {}

    def start(name, attrs):
        if len(stack) > MAX_DEPTH:
            raise _Refused(f"elements nested deeper than {MAX_DEPTH} levels")
        if len(stack) == 1:
            root.attributes = dict(attrs)
        local = name.rsplit(" ", 1)[-1]
        href = None
        if local == "use":
            href = attrs.get("href") or attrs.get(f"{_XLINK} href")
        cost = sum(len(_NUMBER.findall(attrs[k])) for k in ("d", "points") if k in attrs)
        node = _Node(href, cost + (SHAPE_COST if local in _SHAPES else 0))
        stack[-1].children.append(node)
        stack.append(node)
        if "id" in attrs:
            ids.setdefault(attrs["id"], node)

    def end(name):
        stack.pop()

    def doctype(name, sysid, pubid, has_internal_subset):
        if has_internal_subset:
            raise _Refused("the SVG has a DOCTYPE with an internal subset, refused for safety")

    def entity_decl(*args):
        raise _Refused("the SVG declares XML entities, which are refused for safety")

    def external_ref(*args):
        raise _Refused("the SVG references an external entity, which is never fetched")

    parser = expat.ParserCreate(namespace_separator=" ")
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    parser.EntityDeclHandler = entity_decl
    parser.UnparsedEntityDeclHandler = entity_decl
    parser.ExternalEntityRefHandler = external_ref
    try:
        parser.Parse(data, True)
    except _Refused as exc:
        raise InputError(str(exc)) from None
    except expat.ExpatError as exc:
        raise InputError(f"not well-formed XML at line {exc.lineno}, column {exc.offset}: "
                         f"{expat.ErrorString(exc.code)}") from None
    except LookupError as exc:  # an unknown encoding in the XML declaration
        raise InputError(f"cannot read the SVG: {exc}") from None
    except (ValueError, RecursionError) as exc:
        raise InputError(f"cannot parse the SVG ({exc})") from None
    _check_expansion(top, ids)
    return root


def _check_expansion(top: _Node, ids: dict[str, _Node]) -> None:
    """Count elements and coordinates after ``<use>`` inlining; refuse cycles and excess."""
    sizes: dict[int, tuple[int, int]] = {}
    active: set[int] = set()

    def size(node: _Node) -> tuple[int, int]:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in active:
            raise _Refused("the SVG has a <use> element that refers to itself")
        active.add(key)
        parts = [size(c) for c in node.children]
        # svgelements looks up href[1:] whatever the first character is: mirror that
        if node.href and node.href[1:] in ids:
            parts.append(size(ids[node.href[1:]]))
        elements = 1 + sum(p[0] for p in parts)
        cost = node.cost + sum(p[1] for p in parts)
        active.discard(key)
        if elements > MAX_EXPANDED:
            raise _Refused(f"the SVG expands to more than {MAX_EXPANDED} elements "
                           "through <use> references")
        if cost > MAX_SVG_NUMBERS:
            raise _Refused(f"the SVG is too large to read: more than {MAX_SVG_NUMBERS} "
                           f"coordinates (a shape counts as {SHAPE_COST}, <use> references "
                           "included); simplify the drawing first")
        sizes[key] = (elements, cost)
        return sizes[key]

    try:
        size(top)
    except _Refused as exc:
        raise InputError(str(exc)) from None
    except RecursionError:
        raise InputError("the SVG's <use> references are nested too deeply") from None
