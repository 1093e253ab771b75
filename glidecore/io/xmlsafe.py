"""Untrusted XML parsed for what it is: a DOCTYPE, an entity declaration or an external reference is refused in
whatever encoding the document is written (UTF-8, UTF-16 with or without a byte-order mark, Latin-1...).

A byte search for ``<!DOCTYPE`` misses a UTF-16 document; :func:`refuse_declarations` runs the document through
expat first, which decodes it as its XML declaration says, and stops at the first DOCTYPE, entity or notation
declaration, before anything is expanded. Only then is it parsed into a tree.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from xml.parsers import expat

from ..errors import DataFileError


class _Declared(Exception):
    pass


def _stop(*_args):
    raise _Declared


def refuse_declarations(data: bytes, where, member: str) -> None:
    """DataFileError if ``data`` (an XML document, any encoding) declares a DOCTYPE, an entity or a notation, or
    is not well-formed; nothing is expanded or fetched."""
    p = expat.ParserCreate()
    p.StartDoctypeDeclHandler = _stop
    p.EntityDeclHandler = _stop
    p.NotationDeclHandler = _stop
    p.ExternalEntityRefHandler = _stop
    try:
        p.Parse(data, True)
    except _Declared:
        raise DataFileError(where, f"{member} has a DOCTYPE or ENTITY declaration, which SSP and FMI files do not "
                                   "use; glide does not read it") from None
    except (expat.ExpatError, ValueError, LookupError) as exc:
        line, col = getattr(exc, "lineno", 0), getattr(exc, "offset", 0)
        raise DataFileError(where, f"{member} is not well-formed XML (line {line}, column {col})") from None


def parse_untrusted(data: bytes, where, member: str) -> ET.Element:
    """The element tree of the untrusted XML ``data``, after :func:`refuse_declarations`."""
    refuse_declarations(data, where, member)
    try:
        return ET.fromstring(data)
    except (ET.ParseError, ValueError, LookupError) as exc:
        line, col = getattr(exc, "position", (0, 0))
        raise DataFileError(where, f"{member} is not well-formed XML (line {line}, column {col})") from None
