"""``glide report`` of a Reynolds family: one self-contained page, ``<out>/<id>.html``.

The page data come from :func:`glidecore.report.family_page.family_page` (a second of computing: they are
not cached), the markup from the installed template ``family.html.j2``; the file is written to a
temporary name in ``out`` and renamed into place (:func:`glidecore.io.output.write_atomic`), under ``out``
(:func:`glidecore.io.paths.under`). Every text of the user's files on the page (file names, the airfoil's
name) goes through the template's autoescaping; the figures are matplotlib's SVG (text escaped by it).
"""

from __future__ import annotations

from pathlib import Path

from .. import __version__
from ..errors import GlideError
from ..io.names import safe_identifier
from ..io.output import output_folder, write_atomic
from ..io.paths import under

#: names a family's page may not have: the report's own index
RESERVED = ("index",)


def family_page_id(fam: dict) -> str:
    """The page's file name (without ``.html``): a safe identifier from the family file's or folder's name."""
    given = Path(str(fam["file"]))
    return safe_identifier(given.stem if given.is_file() else given.name, "family")


def write_family_report(out_dir, fam: dict, scales, rho: float, size_label: str, page_id: str | None = None) -> Path:
    """Write the page of the Reynolds family ``fam`` (:func:`glidecore.species.files.family_file`) at the size
    ``scales`` (air density ``rho``) into ``out_dir``; returns its path."""
    from ..io.docs_links import docs_links
    from .build import _env
    from .family_page import family_page

    page_id = page_id or family_page_id(fam)
    if page_id in RESERVED:
        raise GlideError(f"{fam['file']}: a family named {page_id!r} would overwrite the report's own {page_id} "
                         "file: rename the folder or file")
    out = output_folder(out_dir)
    page = family_page(fam, scales, rho, size_label, page_id)
    html = _env().get_template("family.html.j2").render(p=page, version=__version__, docs=docs_links(from_dir=out),
                                                      user_file=page["file"])
    return write_atomic(under(out, f"{page_id}.html"), html)
