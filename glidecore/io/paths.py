"""Paths that glide writes, deletes or reads, resolved under the folder they belong to.

Everything glide writes or deletes lies under the folder it was given (``--out``, the cache); a name
from a user file (an id, a scenario name) can never take a write outside it: :func:`under` resolves the
name below the root (following symbolic links) and refuses anything that lands elsewhere.

Input files are data: :func:`regular_input_file` accepts only regular, non-empty files of bounded size,
so that devices, FIFOs, directories and pseudo-files (``/proc/...``) are refused before they are opened.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import DataFileError, OutputError

#: the largest input data file read (a coefficient table is a few kB; a trial spreadsheet a few MB)
MAX_INPUT_BYTES = 64 * 1024 * 1024


def under(root, *parts) -> Path:
    """``root / parts...``, resolved, or OutputError if it is not inside ``root``.

    Each part is one or more path components relative to ``root``; absolute parts, ``..`` that climbs
    out, and symbolic links that point outside are all refused. The root itself is resolved too, so a
    root that is itself a link is fine.
    """
    base = Path(root).resolve()
    for part in parts:
        p = Path(str(part))
        if p.is_absolute() or p.drive:
            raise OutputError(f"refusing to write {str(part)!r}: an absolute name where a name under "
                              f"{str(root)!r} is needed")
    target = base.joinpath(*map(str, parts)).resolve()
    if target != base and base not in target.parents:
        raise OutputError(f"refusing to write {'/'.join(map(str, parts))!r}: it resolves outside the folder "
                          f"{str(root)!r}")
    return target


#: the bidirectional controls (a name that reads otherwise than it is: CVE-2021-42574)
BIDI_CONTROLS = frozenset("\u061c\u200e\u200f\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def name_problem(path) -> str | None:
    """Why the name of ``path`` cannot go into what glide writes (species TOML, Modelica, XML, HTML), or None:
    bytes that are not UTF-8 (a name Python holds with surrogates), control characters (C0, DEL, C1) and
    bidirectional controls."""
    text = str(path)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return "its name is not UTF-8 text"
    if any(ord(c) < 0x20 or 0x7F <= ord(c) <= 0x9F or c in BIDI_CONTROLS for c in text):
        return "its name holds a control character (or a bidirectional control)"
    return None


def shown_path(path) -> str:
    """The name of ``path`` safe to show on one line: non-UTF-8 bytes and control characters as escapes."""
    text = str(path)
    if name_problem(text) is None:
        return text
    out = []
    for c in text:
        if 0xDC80 <= ord(c) <= 0xDCFF:
            out.append(f"\\x{ord(c) - 0xDC00:02x}")
        elif ord(c) < 0x20 or 0x7F <= ord(c) <= 0x9F or c in BIDI_CONTROLS or 0xD800 <= ord(c) <= 0xDFFF:
            out.append(f"\\u{ord(c):04x}" if ord(c) > 0xFF else f"\\x{ord(c):02x}")
        else:
            out.append(c)
    return "".join(out)


def regular_input_file(path, what: str = "file") -> Path:
    """``path`` if it is an existing, regular, non-empty file of at most :data:`MAX_INPUT_BYTES`; else
    DataFileError naming the file and what it is instead. Symbolic links are followed (a link loop is
    refused); nothing of the file's content is read here or shown. A name that is not UTF-8 or holds a control
    character is refused (:func:`name_problem`): it would go into the files glide writes."""
    p = Path(path)
    why = name_problem(p)
    if why:
        raise DataFileError(shown_path(p), f"{what}: {why}; rename the file")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise DataFileError(p, f"{what} does not exist") from None
    except OSError as exc:  # a link loop (ELOOP), a name too long, no permission on a parent
        raise DataFileError(p, f"{what} cannot be opened ({exc.strerror or type(exc).__name__})") from None
    if stat.S_ISDIR(st.st_mode):
        raise DataFileError(p, f"{what} is a folder, not a file: give the file inside it")
    if not stat.S_ISREG(st.st_mode):
        raise DataFileError(p, f"{what} is not a regular file (a device, FIFO or socket): give a data file")
    resolved = p.resolve()
    if resolved.parts[:2] in (("/", "proc"), ("/", "sys")):
        raise DataFileError(p, f"{what} is a system pseudo-file, not a data file")
    if st.st_size == 0:
        raise DataFileError(p, f"{what} is empty")
    if st.st_size > MAX_INPUT_BYTES:
        raise DataFileError(p, f"{what} is {st.st_size / 2**20:.0f} MiB, more than the "
                               f"{MAX_INPUT_BYTES // 2**20} MiB a glide data file may have")
    return p
