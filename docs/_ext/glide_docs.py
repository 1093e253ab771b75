"""Sphinx helpers of glide's documentation (docs/conf.py loads this as the extension ``glide_docs``).

* :func:`figure_scraper`: sphinx-gallery's scraper for the matplotlib ``Figure`` objects that glide's own
  figure code makes (``glidecore.report.figure_set.composed_figure`` and the VPD figures are made with
  matplotlib's object API, outside pyplot, so the matplotlib scraper does not see them);
* public names for private paths: a cross-reference to where an object is defined
  (``glidecore.analysis.basins.Basins``) resolves to where the API reference documents it
  (``glidecore.Basins``);
* every name a public ``__all__`` exports must have a docstring: a missing one is a warning, which the
  build (-W) turns into an error.
"""

from __future__ import annotations

import importlib
import inspect
import re
import weakref

from sphinx.util import logging

logger = logging.getLogger(__name__)

#: figures already put on a gallery page (so that a figure kept in a variable is shown once)
_SCRAPED: "weakref.WeakSet" = weakref.WeakSet()


def _figures(value):
    from matplotlib.figure import Figure

    if isinstance(value, Figure):
        yield value
    elif isinstance(value, (list, tuple)):
        for v in value:
            if isinstance(v, Figure):
                yield v
    elif isinstance(value, dict):
        for v in value.values():
            if isinstance(v, Figure):
                yield v


def figure_scraper(block, block_vars, gallery_conf, **kwargs):
    """sphinx-gallery image scraper: every matplotlib Figure among the example's variables that is not yet
    shown (pyplot's own figures are the matplotlib scraper's, which runs after this one)."""
    import matplotlib.pyplot as plt
    from sphinx_gallery.scrapers import figure_rst

    # pyplot's figures are the matplotlib scraper's (it runs after this one and closes them): mark them seen,
    # so that a closed pyplot figure kept in a variable is not shown a second time by a later block
    managed = [plt.figure(n) for n in plt.get_fignums()]
    for fig in managed:
        _SCRAPED.add(fig)
    new = []
    for value in list(block_vars["example_globals"].values()):
        for fig in _figures(value):
            if fig not in _SCRAPED and fig not in new:
                new.append(fig)
    paths, titles = [], []
    from glidecore.io.legends import settle_legends

    for fig, path in zip(new, block_vars["image_path_iterator"]):
        settle_legends(fig)  # no legend over the data, as in every figure glide writes
        fig.savefig(path, dpi=kwargs.get("dpi", 80), bbox_inches="tight")  # legends below the axes kept
        _SCRAPED.add(fig)
        paths.append(path)
        sup = getattr(fig, "_suptitle", None)
        titles.append(sup.get_text() if sup is not None and sup.get_text() else "")
    if not paths:
        return ""
    # one image each, at the page's width (sphinx-gallery puts several of one block side by side, at half
    # the width, where a figure of glide's is too small to read)
    return "".join(figure_rst([p], gallery_conf["src_dir"], t) for p, t in zip(paths, titles))


# --- cross-references to private module paths ---------------------------------------------------------------

def _resolve(name: str):
    """The object that the dotted ``name`` names, or None."""
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except Exception:  # noqa: BLE001  not a module: try a shorter prefix
            continue
        try:
            for p in parts[i:]:
                obj = getattr(obj, p)
        except AttributeError:
            return None
        return obj
    return None


def _documented(env) -> dict:
    """id(object) -> (documented name, object type) of every Python object the reference documents."""
    cache = getattr(env, "_glide_documented", None)
    objects = env.get_domain("py").objects
    if cache is not None and cache[0] == len(objects):
        return cache[1]
    index = {}
    for name, entry in objects.items():
        obj = _resolve(name)
        if obj is None or isinstance(obj, (int, float, str, bytes, tuple, bool)) or obj is None:
            continue
        index.setdefault(id(obj), (name, entry.objtype))
    env._glide_documented = (len(objects), index)
    return index


def missing_reference(app, env, node, contnode):
    """Resolve a ``py`` reference to where an object is defined (``glidecore.analysis.basins.Basins``) to
    where the reference documents it (``glidecore.Basins``); a reference to a real but undocumented
    object of glide (a private helper, an internal module) shows as code without a link. A reference to
    nothing stays a warning (a broken reference)."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    if not target.startswith("glidecore"):
        return None
    obj = _resolve(target)
    if obj is None:
        return None
    found = _documented(env).get(id(obj))
    if found is not None:
        name, objtype = found
        role = {"function": "func", "class": "class", "method": "meth", "attribute": "attr", "data": "data",
                "module": "mod", "exception": "exc", "property": "attr"}.get(objtype, "obj")
        ref = env.get_domain("py").resolve_xref(env, node.get("refdoc"), app.builder, role, name, node, contnode)
        if ref is not None:
            return ref
    return contnode


# --- every exported name has a docstring ----------------------------------------------------------------------

def _exported() -> set:
    """Dotted names of everything a public ``__all__`` of glidecore exports (functions and classes)."""
    from glidecore import __all__ as top

    out = set()
    packages = ["glidecore"] + [f"glidecore.{m}" for m in PUBLIC_SUBPACKAGES]
    for pkg in packages:
        mod = importlib.import_module(pkg)
        for n in (top if pkg == "glidecore" else getattr(mod, "__all__", [])):
            obj = getattr(mod, n, None)
            if inspect.isclass(obj) or inspect.isfunction(obj):
                out.add(f"{pkg}.{n}")
    return out


#: the subpackages whose ``__all__`` the API reference documents (tests/test_docs.py checks the same list)
PUBLIC_SUBPACKAGES = ("io", "integrate", "aero", "species", "analysis", "fmu", "scenarios", "ssp", "modelica", "design",
                      "report", "cli")


_ROLE = re.compile(r":(?:py:)?(?P<role>func|class|meth|mod|data|attr|obj|exc|const):`(?P<body>[^`]+)`")
_SUBST = re.compile(r"\|(?=\S)([^|`]*?\S)\|")
_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")


def _home(obj, name: str):
    """(module, class) whose namespace the docstring of ``obj`` (documented as ``name``) was written in."""
    if inspect.ismodule(obj):
        return obj.__name__, None
    mod = getattr(obj, "__module__", None)
    if not (isinstance(mod, str) and mod.startswith("glidecore")):
        # a property, an attribute or a constant: the module (and class) of what it belongs to
        parent = _resolve(name.rsplit(".", 1)[0])
        if inspect.ismodule(parent):
            return parent.__name__, None
        return getattr(parent, "__module__", None), getattr(parent, "__qualname__", None)
    qual = getattr(obj, "__qualname__", "")
    owner = qual if inspect.isclass(obj) else qual.rsplit(".", 1)[0] if "." in qual else None
    return mod, owner


def _qualified(target: str, module: str | None, owner: str | None, is_module: bool) -> str | None:
    """The fully qualified name that ``target`` (as written in a docstring of ``module``) names, or None."""
    if target.startswith("glidecore"):
        return None  # already qualified: Sphinx and missing_reference take it from here
    cands = []
    if target.startswith("."):
        t = target.lstrip(".")
        base = module if is_module else (module or "").rsplit(".", 1)[0]
        cands += [f"{base}.{t}", f"{(module or '').rsplit('.', 1)[0]}.{t}"]
    else:
        if module and owner:
            cands.append(f"{module}.{owner}.{target}")
        if module:
            cands += [f"{module}.{target}", f"{module.rsplit('.', 1)[0]}.{target}"]
        cands.append(f"glidecore.{target}")
    for c in cands:
        if c.startswith("glidecore") and _resolve(c) is not None:
            return c
    return None


def _fix_line(line: str, module, owner, is_module) -> str:
    """Qualify the relative cross-references of one docstring line; escape ``|x|`` outside literals (plain
    text for an absolute value, not a substitution)."""
    def role(m):
        body = m.group("body")
        if "<" in body and body.endswith(">"):
            title, target = body[:-1].split("<", 1)
            title, target = title.strip(), target.strip()
        else:
            title, target = None, body.strip()
        short = target.startswith("~")
        target = target.lstrip("~!")
        full = _qualified(target, module, owner, is_module)
        if full is None:
            return m.group(0)
        shown = title or (target.lstrip(".").rsplit(".", 1)[-1] if short else target.lstrip("."))
        return f":{m.group('role')}:`{shown} <{full}>`"

    parts = _LITERAL.split(line)
    out = []
    for i, part in enumerate(parts):
        if i % 2 == 1:  # a literal or an interpreted text (a role's body): as it is
            out.append(part)
        else:
            out.append(_SUBST.sub(lambda m: "\\|" + m.group(1) + "\\|", part))
    line = "".join(out)
    return _ROLE.sub(role, line)


def process_docstring(app, what, name, obj, options, lines):
    """Qualify relative cross-references (``:func:`box_containing``` in glidecore.analysis.vpd), escape
    ``|a|``; warn about an exported function or class without a docstring."""
    module, owner = _home(obj, name)
    in_literal, indent = False, 0
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        ind = len(line) - len(stripped)
        if in_literal and stripped and ind <= indent:
            in_literal = False
        if not in_literal:
            lines[i] = _fix_line(line, module, owner, what == "module")
            if line.rstrip().endswith("::"):
                in_literal, indent = True, ind
    if what not in ("function", "class", "exception"):
        return
    exported = getattr(app.env, "_glide_exported", None) or _exported()
    app.env._glide_exported = exported
    if name in exported and not inspect.getdoc(obj) and name not in DOCSTRING_PENDING:
        logger.warning(f"{name} is exported (__all__) but has no docstring", type="glide", subtype="docstring")


#: exported names whose docstring is still to come; remove a name once it has one (empty: every exported
#: name has its docstring)
DOCSTRING_PENDING: set = set()


def setup(app):
    app.connect("missing-reference", missing_reference)
    app.connect("autodoc-process-docstring", process_docstring)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "env_version": 1}


__all__ = ["figure_scraper", "missing_reference", "process_docstring", "setup"]
