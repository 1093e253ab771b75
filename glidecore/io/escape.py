"""Text from user files in generated code: one escaping function per target language.

glide prefers not to copy free text (a species' name, source or note) into generated programs at all;
where a text must appear (a comment that says what a file is, a string constant, an XML attribute, a
Modelica description), it goes through the function of that language here. Each returns text that the
language reads as exactly one comment, string or attribute value, whatever the input holds: comment
terminators, quotes, backslashes, newlines, ``%``, control characters, non-ASCII letters.
"""

from __future__ import annotations

import re

_XML_INVALID = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def _ascii(text: str) -> str:
    """``text`` with every character outside printable ASCII written as ``\\uXXXX`` (or ``\\UXXXXXXXX``)."""
    out = []
    for ch in str(text):
        o = ord(ch)
        out.append(ch if 0x20 <= o < 0x7F else f"\\u{o:04x}" if o <= 0xFFFF else f"\\U{o:08x}")
    return "".join(out)


def c_comment(text: str) -> str:
    """The body of one C block comment ``/* ... */`` showing ``text``.

    Printable ASCII only (others as ``\\uXXXX`` spelled with a ``u+`` so that no backslash sequence
    remains), on one line; ``*/``, ``/*`` and ``//`` are broken up, and ``?`` is written ``(?)`` so that
    no trigraph (``??/`` splices lines in old compilers) can form.
    """
    s = _ascii(text).replace("\\", "u+").replace("?", "(?)")
    while "*/" in s or "/*" in s or "//" in s:
        s = s.replace("*/", "* /").replace("/*", "/ *").replace("//", "/ /")
    return s


def c_string(text: str) -> str:
    """A C string literal (with its quotes) whose value is the UTF-8 bytes of ``text``.

    Printable ASCII except ``"``, ``\\`` and ``?`` stays as it is; every other byte is a three-digit octal
    escape (octal, not hex: a hex escape would swallow the digits that follow it).
    """
    out = ['"']
    for b in str(text).encode("utf-8"):
        ch = chr(b)
        out.append(ch if 0x20 <= b < 0x7F and ch not in '"\\?' else f"\\{b:03o}")
    out.append('"')
    return "".join(out)


def xml_text(text: str) -> str:
    """``text`` with the characters XML 1.0 forbids (most control characters) replaced by U+FFFD.

    Markup characters (``<``, ``&``, quotes) are left to the XML writer (ElementTree escapes them); this
    removes what no escaping can make valid.
    """
    return _XML_INVALID.sub("\ufffd", str(text))


#: bidirectional controls and the C1 controls: a string that displays otherwise than it reads (CVE-2021-42574)
_INVISIBLE = re.compile("[\u0080-\u009f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def modelica_string(text: str) -> str:
    """A Modelica string literal (with its quotes) showing ``text``: ``"`` and ``\\`` escaped, control
    characters as escapes or dropped, bidirectional and C1 controls replaced by U+FFFD, non-ASCII letters kept
    (Modelica files are UTF-8)."""
    table = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\r": "\\r", "\t": "\\t", "\a": "\\a", "\b": "\\b",
             "\f": "\\f", "\v": "\\v", "?": "\\?"}
    return '"' + "".join(table.get(ch, "" if ord(ch) < 0x20 or ord(ch) == 0x7F else ch)
                         for ch in _INVISIBLE.sub("\ufffd", xml_text(text))) + '"'
