"""Every public name of the facade (``glidecore._EXPORTS``) has a docstring in numpydoc form, parsed by
numpydoc's own validator (``numpydoc.validate``, from PyPI; in the ``test`` and ``docs`` extras).

The codes checked (numpydoc's numbering) and why:

* GL08 (no docstring), SS01 (no one-line summary): the least a reader of ``help()`` needs;
* GL06 (unknown section), GL07 (sections out of order), GL03 (double blank lines), GL10 (a reST directive
  without ``::``): a section numpydoc does not know, or one out of order, silently vanishes from the
  rendered API reference;
* PR01 (a parameter of the signature not documented), PR02 (a documented parameter not in the signature),
  PR03 (documented in another order than the signature), PR04 (no type), PR07 (no description),
  PR10 (no space before the colon): the Parameters section matches what the code takes, each with its
  type and a description (units live in the descriptions). For classes the signature is the
  constructor's, so a dataclass documents its fields (with units) under Parameters. Fields whose name
  starts with ``_`` are private and exempt from PR01; an Enum's signature is Enum's own machinery, so an
  Enum documents its members under Attributes instead and is exempt from PR01;
* RT01 (a function that returns has no Returns section), RT03 (a return value without a description);
* and one check numpydoc has not, named RS01 here: a function whose own body has a ``raise`` statement
  documents a Raises section; and one named CL01: a class (not an exception) has a Parameters or an
  Attributes section.

Left out on purpose: SS02-SS06, ES01, PR05/PR06/PR08/PR09, RT02/RT04/RT05, GL01/GL02 (style of summaries
and punctuation, where glide's house style of a one-sentence summary on the quote line differs), SA01
(See Also) and EX01 (Examples): the guide pages hold the examples.
"""

import ast
import enum
import inspect
import textwrap

import pytest

import glidecore

from numpydoc import validate  # noqa: E402  (the test extra: pip install '.[test]')

CHECKED = {"GL03", "GL06", "GL07", "GL08", "GL10", "SS01", "PR02", "PR03", "PR04", "PR07", "PR10", "RT01",
           "RT03"}


def _validator(name: str):
    from numpydoc.docscrape import get_doc_object
    return validate.Validator(get_doc_object(validate.Validator._load_obj(f"glidecore.{name}")))


def _own_raise(func) -> bool:
    """Whether ``func``'s own body (not a nested function's) has a ``raise`` statement."""
    try:
        tree = ast.parse(textwrap.dedent(inspect.getsource(func)))
    except (OSError, TypeError):
        return False
    top = tree.body[0]
    todo = list(ast.iter_child_nodes(top))
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Raise):
            return True
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            todo.extend(ast.iter_child_nodes(node))
    return False


def problems(name: str) -> list[str]:
    """The checked codes that ``glidecore.<name>``'s docstring breaks, as ``CODE: message`` lines."""
    obj = getattr(glidecore, name)
    result = validate.validate(f"glidecore.{name}")
    out = [f"{code}: {msg}" for code, msg in result["errors"] if code in CHECKED]
    if not result["docstring"]:
        return out
    v = _validator(name)
    is_enum = inspect.isclass(obj) and issubclass(obj, enum.Enum)
    if not is_enum:
        missing = [p for p in v.signature_parameters if p.lstrip("*") not in v.doc_parameters
                   and p not in v.doc_parameters and not p.lstrip("*").startswith("_")]
        if missing:
            out.append(f"PR01: parameters {missing} not documented")
    if inspect.isfunction(obj) and _own_raise(obj) and not v.doc["Raises"]:
        out.append("RS01: the function raises, but has no Raises section")
    if inspect.isclass(obj) and not issubclass(obj, BaseException) \
            and not (v.doc["Parameters"] or v.doc["Attributes"]):
        out.append("CL01: a class without a Parameters or Attributes section")
    return out


def test_the_facade_has_about_57_names():
    # guards the parametrisation below against an empty or renamed _EXPORTS
    assert len(glidecore._EXPORTS) >= 50


@pytest.mark.parametrize("name", sorted(glidecore._EXPORTS))
def test_docstring_is_in_numpydoc_form(name):
    found = problems(name)
    assert not found, f"glidecore.{name}: " + "; ".join(found)


def _sample(doc: str):
    def f(a, b):  # a stand-in with the docstring under test
        pass
    f.__doc__ = doc
    return f


@pytest.mark.filterwarnings("ignore:Unknown section")
def test_the_checks_catch_a_missing_parameter_and_an_unknown_section(monkeypatch):
    """The checks can fail: a docstring that forgets a parameter, names one the signature lacks and has a
    section numpydoc does not know is reported with PR01, PR02 and GL06."""
    bad = _sample("Add.\n\nParameters\n----------\na : float\n    One.\nc : float\n    Not there.\n\n"
                  "Result\n------\nfloat\n    The sum.\n")
    monkeypatch.setattr(glidecore, "_bad_sample", bad, raising=False)
    found = " ".join(problems("_bad_sample"))
    for code in ("PR01", "PR02", "GL06"):
        assert code in found, (code, found)


def test_the_raises_check_catches_an_undocumented_raise(monkeypatch):
    def g(a):
        """Check.

        Parameters
        ----------
        a : float
            A value.
        """
        if a < 0:
            raise ValueError("a < 0")
    monkeypatch.setattr(glidecore, "_bad_raise", g, raising=False)
    assert any(p.startswith("RS01") for p in problems("_bad_raise"))
