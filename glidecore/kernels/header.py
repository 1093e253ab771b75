"""The coefficient tables as C: the part of ``glide_model.h`` that the native FMUs and the compiled kernels share.

Every number is written with ``repr`` (shortest round-trip form), so the C tables are the Python tables bit
for bit; infinite range limits are ``HUGE_VAL``. No free text goes into the header.
"""

from __future__ import annotations

#: the flags of glide's C (native FMUs and kernels): C99, every warning an error, no fused multiply-add (so that
#: C gives the Python model's numbers)
C_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-ffp-contract=off", "-fPIC")


def c_double(x: float) -> str:
    """A double as C source, exactly (``repr``); +-inf as ``HUGE_VAL``."""
    if x == float("inf"):
        return "HUGE_VAL"
    if x == float("-inf"):
        return "(-HUGE_VAL)"
    return repr(float(x))


def c_array(name: str, values) -> str:
    """``static const double name[n] = {...};`` with the values exactly."""
    vals = [repr(float(v)) for v in values]
    lines = [", ".join(vals[i:i + 4]) for i in range(0, len(vals), 4)]
    return f"static const double {name}[{len(vals)}] = {{\n    " + ",\n    ".join(lines) + "\n};\n"


def table_lines(coefficients: dict) -> list[str]:
    """The tables of :meth:`glidecore.runtime.tables.CoefficientTables.as_dict` as C lines: for lift and drag
    ``GLIDE_<NAME>_N`` (pieces), ``GLIDE_<NAME>_K`` (coefficients per piece), ``glide_<name>_breaks`` and
    ``glide_<name>_coeffs``; and ``GLIDE_ALPHA_MIN``, ``GLIDE_ALPHA_MAX`` (rad)."""
    out = []
    for name in ("lift", "drag"):
        table = coefficients[name]
        out.append(f"#define GLIDE_{name.upper()}_N {len(table['coeffs'])}")
        out.append(f"#define GLIDE_{name.upper()}_K {len(table['coeffs'][0])}")
        out.append(c_array(f"glide_{name}_breaks", table["breaks"]))
        out.append(c_array(f"glide_{name}_coeffs", [c for row in table["coeffs"] for c in row]))
    lo = float("-inf") if coefficients["alpha_min"] is None else coefficients["alpha_min"]
    hi = float("inf") if coefficients["alpha_max"] is None else coefficients["alpha_max"]
    out += [f"#define GLIDE_ALPHA_MIN {c_double(lo)}", f"#define GLIDE_ALPHA_MAX {c_double(hi)}"]
    return out
